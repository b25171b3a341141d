// The mean-field JSON codec and the mean-field presets: every mean-field
// preset loads, takes --set R_MF / species.1.mass / species.1.count, and bad
// values or unknown keys are refused by key name.
#include "server/io/mean_field_json.h"

#include <gtest/gtest.h>

#include <string>

#include "server/io/json_path.h"
#include "server/io/json_reader.h"
#include "server/io/presets.h"

namespace gran {
namespace {

using nlohmann::json;

PresetStore store() { return PresetStore(default_presets_dir()); }

std::string error_field(const json& doc) {
  try {
    mean_field_params_from_json(doc);
  } catch (const FieldError& e) {
    return e.field();
  }
  return "";
}

TEST(MeanFieldJson, EveryMeanFieldPresetLoadsAndTakesTheDocumentedSets) {
  int seen = 0;
  for (const auto& name : store().names()) {
    json doc = store().load(name);
    if (doc.value("model", "") != "meanfield") continue;
    ++seen;
    apply_assignment(doc, "R_MF=12");
    apply_assignment(doc, "species.1.mass=4");
    apply_assignment(doc, "species.1.count=20");
    const MeanFieldParams p = mean_field_params_from_json(doc);
    EXPECT_DOUBLE_EQ(p.R_MF, 12.0) << name;
    EXPECT_DOUBLE_EQ(p.species[1].mass, 4.0) << name;
    EXPECT_DOUBLE_EQ(p.species[1].count, 20.0) << name;
    if (doc.contains("sweep")) {
      EXPECT_NO_THROW(phase_sweep_from_json(doc)) << name;
    }
  }
  EXPECT_EQ(seen, 6);  // mft_solut-A..D, phase1, phase2
}

TEST(MeanFieldJson, MftSolutPresetsCarryTheConventionAndThePaperValues) {
  const double R[] = {6.0, 12.0, 24.0, 48.0};
  const char* panels = "ABCD";
  for (int k = 0; k < 4; ++k) {
    const MeanFieldParams p =
        mean_field_params_from_json(store().load(std::string("mft_solut-") + panels[k]));
    EXPECT_DOUBLE_EQ(p.R_MF, R[k]);
    EXPECT_DOUBLE_EQ(p.species[0].count, 70.0);
    EXPECT_DOUBLE_EQ(p.species[1].count, 20.0);
    EXPECT_DOUBLE_EQ(p.species[1].mass / p.species[0].mass, 8.0);
    EXPECT_DOUBLE_EQ(p.area, p.sigma * p.u_s * p.tau_s);  // docs/mean-field.md
    EXPECT_DOUBLE_EQ(p.Lx, 27.0 * p.sigma);
    EXPECT_DOUBLE_EQ(p.r, 0.85);
    EXPECT_DOUBLE_EQ(p.t_end, 4000.0);
  }
  const PhaseSweep s1 = phase_sweep_from_json(store().load("phase1"));
  EXPECT_EQ(s1.axis, SweepAxis::kMassRatio);
  const PhaseSweep s2 = phase_sweep_from_json(store().load("phase2"));
  EXPECT_EQ(s2.axis, SweepAxis::kHeavyFraction);
  EXPECT_DOUBLE_EQ(s2.base.species[1].mass / s2.base.species[0].mass, 4.0);
  EXPECT_DOUBLE_EQ(s2.base.total_count(), 90.0);
}

TEST(MeanFieldJson, UnknownKeysAndBadValuesNameTheKey) {
  json doc = store().load("mft_solut-B");
  json bad = doc;
  bad["colour"] = "red";
  EXPECT_EQ(error_field(bad), "colour");
  bad = doc;
  bad["species"][1]["count"] = -5;
  EXPECT_EQ(error_field(bad), "species.1.count");
  bad = doc;
  bad["r"] = 1.5;
  EXPECT_EQ(error_field(bad), "r");
  bad = doc;
  bad["r"] = 0.0;
  EXPECT_EQ(error_field(bad), "r");
  bad = doc;
  bad["R_MF"] = nullptr;
  bad["eta"] = -0.1;
  EXPECT_EQ(error_field(bad), "eta");
  bad = doc;
  bad["eta"] = 0.1;  // and R_MF still there
  EXPECT_EQ(error_field(bad), "eta");
  bad = doc;
  bad["initial"]["n"] = json::array({json::array({35.0, 10.0})});
  EXPECT_EQ(error_field(bad), "initial.n");
  bad = doc;
  bad["species"][0]["colour"] = 1;
  EXPECT_EQ(error_field(bad), "species.0.colour");
  bad = doc;
  bad["exchange_energy"] = "guessed";
  EXPECT_EQ(error_field(bad), "exchange_energy");
  json sweep = store().load("phase1");
  sweep["sweep"]["nx"] = 0;
  try {
    phase_sweep_from_json(sweep);
    FAIL();
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "sweep.nx");
  }
}

TEST(MeanFieldJson, EtaInsteadOfRMFRoundTrips) {
  json doc = store().load("mft_solut-B");
  apply_assignment(doc, "R_MF=null");
  apply_assignment(doc, "eta=0.2");
  const MeanFieldParams p = mean_field_params_from_json(doc);
  EXPECT_TRUE(p.eta_given);
  EXPECT_DOUBLE_EQ(p.eta_value(), 0.2);
  const MeanFieldParams q = mean_field_params_from_json(mean_field_params_to_json(p));
  EXPECT_TRUE(q.eta_given);
  EXPECT_DOUBLE_EQ(q.eta, 0.2);
  EXPECT_DOUBLE_EQ(q.control_parameter(), p.control_parameter());
}

TEST(MeanFieldJson, SummaryOfASettledRunNamesItsFixedPoints) {
  const MeanFieldModel m(mean_field_params_from_json(store().load("mft_solut-D")));
  const RegimeResult r = classify_run(m, RegimeOptions{});
  const json s = regime_summary_json(m, r);
  EXPECT_EQ(s["regime"], "asymmetric");
  EXPECT_TRUE(s["period"].is_null());
  EXPECT_TRUE(s["amplitude"].is_null());
  ASSERT_EQ(s["fixed_points"].size(), 2u);
  EXPECT_EQ(s["fixed_points"][0]["symmetric"], true);
  EXPECT_EQ(s["fixed_points"][1]["stable"], true);
  EXPECT_EQ(s["eigenvalues"].size(), 6u);
  EXPECT_DOUBLE_EQ(s["R_MF"].get<double>(), 48.0);
}

}  // namespace
}  // namespace gran

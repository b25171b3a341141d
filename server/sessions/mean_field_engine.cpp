#include "server/sessions/mean_field_engine.h"

#include <cmath>
#include <stdexcept>

#include "core/meanfield/cvode_integrator.h"
#include "core/meanfield/mean_field.h"
#include "core/meanfield/mean_field_analysis.h"
#include "server/io/json_reader.h"
#include "server/io/mean_field_json.h"

namespace gran {

using nlohmann::json;

MeanFieldParams meanfield_session_params(const json& config) {
  json doc = config;
  doc["model"] = "meanfield";
  return mean_field_params_from_json(doc);
}

namespace {

// The session's time unit for the mean field is the model's own (tau_s = 1
// by default): a "cycle" is one unit of t, sample_every is in that unit.
class MeanFieldEngine final : public SessionEngine {
 public:
  MeanFieldEngine(MeanFieldParams params, double sample_every, double t, std::vector<double> y,
                  double next_sample, std::uint64_t steps)
      : params_(std::move(params)),
        sample_every_(sample_every),
        t_(t),
        y_(std::move(y)),
        next_sample_(next_sample),
        steps_before_(steps) {
    layout_.model = SessionModel::kMeanField;
    layout_.compartments = params_.compartments;
    for (const MeanFieldSpecies& s : params_.species) layout_.species.push_back(s.name);
    rebuild();
  }

  SessionModel model() const override { return SessionModel::kMeanField; }
  const SeriesLayout& layout() const override { return layout_; }
  double sample_every() const override { return sample_every_; }
  double time() const override { return t_; }
  double cycle() const override { return t_; }
  std::uint64_t events() const override {
    return steps_before_ + static_cast<std::uint64_t>(cvode_->stats().steps);
  }

  bool advance(double target_cycle, std::uint64_t budget, double max_cycles) override {
    const double goal = std::min(target_cycle, t_ + max_cycles);
    const std::uint64_t start = events();
    std::uint64_t samples = 0;
    while (t_ < goal - 1e-12 * std::max(1.0, std::fabs(goal)) && events() - start < budget &&
           samples < kMaxSamplesPerChunk) {
      const double t_out = std::min(next_sample_, goal);
      double t = t_;
      cvode_->advance(t_out, y_.data(), &t);
      t_ = t;
      if (t_ >= next_sample_ - 1e-12 * std::max(1.0, next_sample_)) {
        push_row();
        ++samples;
        next_sample_ += sample_every_;
      }
    }
    return t_ >= target_cycle - 1e-9 * std::max(1.0, std::fabs(target_cycle));
  }

  void take_rows(std::vector<double>& rows) override {
    rows.insert(rows.end(), pending_.begin(), pending_.end());
    pending_.clear();
  }

  json config() const override { return mean_field_params_to_json(params_); }
  json derived() const override {
    return {{"R_MF", params_.control_parameter()}, {"eta", params_.eta_value()}};
  }
  std::vector<std::string> live_keys() const override { return {"R_MF", "eta", "r"}; }

  json apply_live(const json& patch) override {
    MeanFieldParams trial = params_;
    ObjectReader in(patch, "");
    if (const json* v = in.get("R_MF"); v && !v->is_null()) {
      if (!v->is_number()) throw FieldError("R_MF", "expected a number, got " + show_json(*v));
      trial.R_MF = v->get<double>();
      trial.eta_given = false;
    }
    if (const json* v = in.get("eta"); v && !v->is_null()) {
      if (!v->is_number()) throw FieldError("eta", "expected a number, got " + show_json(*v));
      if (patch.contains("R_MF") && !patch["R_MF"].is_null()) {
        throw FieldError("eta", "given together with R_MF: give one of them");
      }
      trial.eta = v->get<double>();
      trial.eta_given = true;
    }
    in.number("r", trial.r);
    in.finish();
    // Validate through the codec: the same messages as at creation.
    trial = meanfield_session_params(mean_field_params_to_json(trial));
    params_ = trial;
    steps_before_ = events();
    rebuild();
    json set = {{"r", params_.r}, {"R_MF", params_.control_parameter()}};
    if (params_.eta_given) set["eta"] = params_.eta;
    return set;
  }

  json observables() const override {
    json out = mean_field_state_json(*model_, t_, y_.data());
    out["eta"] = params_.eta_value();
    out["R_MF"] = params_.control_parameter();
    out["species"] = layout_.species;
    try {
      out["symmetric_fixed_point"] = fixed_point_json(*model_, symmetric_fixed_point(*model_));
    } catch (const std::exception& e) {
      out["symmetric_fixed_point"] = nullptr;
      out["symmetric_fixed_point_error"] = e.what();
    }
    return out;
  }
  bool has_snapshot() const override { return false; }
  Snapshot snapshot() const override { return {}; }

  std::string save() const override {
    return json({{"params", mean_field_params_to_json(params_)},
                 {"t", t_},
                 {"y", y_},
                 {"next_sample", next_sample_},
                 {"steps", events()}})
        .dump();
  }

 private:
  void rebuild() {
    model_ = std::make_unique<MeanFieldModel>(params_);
    if (static_cast<int>(y_.size()) != model_->dimension()) {
      throw std::invalid_argument("mean-field state has " + std::to_string(y_.size()) +
                                  " components, the model " +
                                  std::to_string(model_->dimension()));
    }
    const MeanFieldModel* m = model_.get();
    cvode_ = std::make_unique<CvodeIntegrator>(
        m->dimension(), [m](double, const double* y, double* ydot) { return m->rhs(y, ydot); },
        [m](double, const double* y, double* jac) { return m->jacobian(y, jac); },
        solver_options(*m), t_, y_.data());
  }

  void push_row() {
    const int K = layout_.compartments;
    const int S = layout_.species_count();
    pending_.push_back(t_);
    pending_.push_back(params_.control_parameter());
    pending_.push_back(params_.r);
    for (int a = 0; a < K; ++a) {
      for (int mu = 0; mu < S; ++mu) pending_.push_back(model_->n(y_.data(), a, mu));
    }
    for (int a = 0; a < K; ++a) {
      for (int mu = 0; mu < S; ++mu) pending_.push_back(model_->T(y_.data(), a, mu));
    }
  }

  MeanFieldParams params_;
  double sample_every_;
  double t_;
  std::vector<double> y_;
  double next_sample_;
  std::uint64_t steps_before_;  // CVODE steps of integrators replaced by live changes
  std::unique_ptr<MeanFieldModel> model_;
  std::unique_ptr<CvodeIntegrator> cvode_;
  std::vector<double> pending_;
  SeriesLayout layout_;
};

}  // namespace


std::unique_ptr<SessionEngine> make_meanfield_engine(const EngineSpec& spec) {
  MeanFieldParams params = meanfield_session_params(spec.config);
  std::vector<double> y;
  try {
    y = MeanFieldModel(params).initial_state();
  } catch (const std::exception& e) {
    throw FieldError("initial", std::string("no initial state: ") + e.what());
  }
  return std::make_unique<MeanFieldEngine>(std::move(params), spec.sample_every, 0.0,
                                           std::move(y), spec.sample_every, 0);
}

std::unique_ptr<SessionEngine> load_meanfield_engine(const EngineSpec& spec,
                                                     const std::string& saved) {
  const json doc = parse_json_text(saved, "engine");  // throws on damage: reported as state.engine
  MeanFieldParams params = meanfield_session_params(doc.at("params"));
  return std::make_unique<MeanFieldEngine>(
      std::move(params), spec.sample_every, doc.at("t").get<double>(),
      doc.at("y").get<std::vector<double>>(), doc.at("next_sample").get<double>(),
      doc.at("steps").get<std::uint64_t>());
}

}  // namespace gran

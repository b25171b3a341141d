#include "server/io/json_path.h"

#include <gtest/gtest.h>

#include "server/io/json_reader.h"

namespace {

using nlohmann::json;

TEST(JsonPath, SetsNestedKeysAndListItems) {
  json doc = {{"drive", {{"frequency", 47.0}}}, {"species", json::array({{}, {{"mass", 1.0}}})}};
  gran::apply_assignment(doc, "drive.frequency=50");
  gran::apply_assignment(doc, "species.1.mass=0.1309");
  gran::apply_assignment(doc, "box.periodic_x=true");
  gran::apply_assignment(doc, "drive.waveform=sine");
  EXPECT_EQ(doc["drive"]["frequency"], 50);
  EXPECT_DOUBLE_EQ(doc["species"][1]["mass"].get<double>(), 0.1309);
  EXPECT_EQ(doc["box"]["periodic_x"], true);
  EXPECT_EQ(doc["drive"]["waveform"], "sine");
}

TEST(JsonPath, RejectsBadAssignmentsNamingThePath) {
  json doc = {{"species", json::array({{}})}, {"gravity", 981.0}};
  EXPECT_THROW(gran::apply_assignment(doc, "novalue"), gran::FieldError);
  try {
    gran::apply_assignment(doc, "species.3.mass=1");
    FAIL();
  } catch (const gran::FieldError& e) {
    EXPECT_EQ(e.field(), "species.3");
  }
  try {
    gran::apply_assignment(doc, "gravity.x=1");
    FAIL();
  } catch (const gran::FieldError& e) {
    EXPECT_EQ(e.field(), "gravity.x");
  }
}

}  // namespace

// The `paper-plus` example scene (io/example_scenes.cpp): the `paper` scene
// with Keller-Miksis bubbles and, besides the paper scene's fluid forces,
// the added-mass force. It must validate, record what it adds among the
// effects a result lists, and stay the paper scene in everything else (it
// is made from `paper`; this holds whoever changes how).
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "plan/effect_plan.hpp"

namespace sonodem {
namespace {

using google::protobuf::util::MessageDifferencer;

io::PreparedScene prepared(const std::string& name) {
  const auto example = io::find_example_scene(name);
  EXPECT_TRUE(example.has_value()) << name;
  return io::prepare(io::parse_scene_json(example ? example->json : "{}"));
}

bool contains(const std::vector<std::string>& list, const std::string& item) {
  return std::find(list.begin(), list.end(), item) != list.end();
}

TEST(PaperPlusScene, IsListedValidatesAndRecordsAddedMassAndKellerMiksis) {
  // `sonodem scene list` prints example_scenes().
  const auto& all = io::example_scenes();
  EXPECT_TRUE(std::any_of(all.begin(), all.end(), [](const io::ExampleScene& e) { return e.name == "paper-plus"; }));
  const io::PreparedScene plus = prepared("paper-plus");
  ASSERT_TRUE(plus.violations.empty()) << io::describe(plus.violations);
  const EffectPlan plan = plan_effects(plus.resolved);
  EXPECT_TRUE(plan.coupled);
  EXPECT_TRUE(contains(plan.effects, "fluid_force=added_mass")) << ::testing::PrintToString(plan.effects);
  EXPECT_TRUE(contains(plan.effects, "fluid_force=pressure_gradient")) << ::testing::PrintToString(plan.effects);
  EXPECT_TRUE(contains(plan.effects, "bubble_field=keller_miksis")) << ::testing::PrintToString(plan.effects);
  EXPECT_TRUE(plan.fluid_forces.has(dem::FluidForce::kAddedMass));
  // The paper scene itself does not switch added mass on.
  const io::PreparedScene paper = prepared("paper");
  ASSERT_TRUE(paper.violations.empty()) << io::describe(paper.violations);
  EXPECT_FALSE(plan_effects(paper.resolved).fluid_forces.has(dem::FluidForce::kAddedMass));
}

TEST(PaperPlusScene, IsThePaperSceneWithKellerMiksisAndAddedMass) {
  const io::PreparedScene paper = prepared("paper");
  const io::PreparedScene plus = prepared("paper-plus");
  ASSERT_TRUE(paper.violations.empty() && plus.violations.empty());
  // Its forces: the paper scene's (pressure_gradient among them), plus added_mass.
  std::set<std::string> expected(paper.validated.effects().fluid_forces().begin(),
                                 paper.validated.effects().fluid_forces().end());
  EXPECT_TRUE(expected.count("pressure_gradient")) << "the paper's Table III has it";
  expected.insert("added_mass");
  const std::set<std::string> forces(plus.validated.effects().fluid_forces().begin(),
                                     plus.validated.effects().fluid_forces().end());
  EXPECT_EQ(forces, expected);
  EXPECT_EQ(plus.validated.effects().bubbles(), "keller_miksis");
  // Everything else is the paper scene's, field for field.
  v1::Scene same = plus.validated;
  same.set_name(paper.validated.name());
  same.set_description(paper.validated.description());
  same.mutable_effects()->set_bubbles(paper.validated.effects().bubbles());
  *same.mutable_effects()->mutable_fluid_forces() = paper.validated.effects().fluid_forces();
  std::string differences;
  MessageDifferencer d;
  d.ReportDifferencesToString(&differences);
  EXPECT_TRUE(d.Compare(same, paper.validated)) << differences;
}

}  // namespace
}  // namespace sonodem

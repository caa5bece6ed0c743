// The effect registry and the plan a scene resolves to; and the proof that
// a new normal contact law is one file plus one row: a test-only law (a
// linear spring) defined here, registered at run time, validated, costed
// and run through run_simulation, against the analytic rebound.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem_stage/normal_law_entry_for.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/effect_plan.hpp"
#include "plan/effect_registry.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

// ---- The test-only law: all a new normal law has to write. ----

// F = k delta while the spheres overlap; no adhesion, no history.
struct LinearSpringNormal {
  static constexpr const char* keyword = "test_linear_spring";
  static constexpr double kStiffnessNPerM = 1.68e4;
  static double interaction_overlap_m(const dem::PairProperties&) { return 0.0; }
  static double rest_overlap_m(const dem::PairProperties&) { return 0.0; }
  static dem::NormalResult evaluate(const dem::PairProperties& pair, double overlap_m, dem::ContactHistory& history) {
    dem::NormalResult r;
    if (overlap_m <= 0) {
      history.bonded = false;
      return r;
    }
    history.bonded = true;
    r.in_contact = true;
    r.force_n = kStiffnessNPerM * overlap_m;
    r.contact_radius_m = std::sqrt(pair.effective_radius_m * overlap_m);  // Hertz geometry, for Thornton-Yin
    return r;
  }
  static double sliding_normal_load_n(const dem::PairProperties&, double normal_force_n) { return normal_force_n; }
};

const dem::NormalLawEntry& linear_spring_entry() {
  static const dem::NormalLawEntry entry =
      dem::normal_law_entry_for<LinearSpringNormal>("test only: a linear spring, no adhesion");
  return entry;
}

// The row. A built-in law writes it in plan/effect_registry.cpp instead.
void register_linear_spring() {
  auto& registry = EffectRegistry::instance();
  if (registry.find(EffectSlot::kNormalContact, LinearSpringNormal::keyword) != nullptr) return;
  registry.add({.slot = EffectSlot::kNormalContact,
                .keyword = LinearSpringNormal::keyword,
                .description = linear_spring_entry().description,
                .normal_law = &linear_spring_entry()});
}

// Two equal particles meeting head on at +-v along x.
Scene head_on_impact(const std::string& law, double speed_m_s) {
  Scene s;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = law;
  s.effects.tangential_contact = "none";
  const double r = s.particles.radius_m;
  const double gap = 0.2e-6;
  ExplicitParticle a, b;
  a.position_m = {-(r + gap / 2), 0, 0};
  a.velocity_m_s = {speed_m_s, 0, 0};
  b.position_m = {r + gap / 2, 0, 0};
  b.velocity_m_s = {-speed_m_s, 0, 0};
  s.particles.explicit_particles = {a, b};
  s.end_time_s = 1e-6;
  s.outputs.snapshot_times_s = {1e-6};
  return s;
}

TEST(EffectRegistry, EverySlotHasItsModelsAndAnOffOrDefaultFirst) {
  const auto& registry = EffectRegistry::instance();
  auto keywords = [&](EffectSlot slot) {
    std::vector<std::string> out;
    for (auto k : registry.keywords(slot)) out.emplace_back(k);
    return out;
  };
  EXPECT_EQ(keywords(EffectSlot::kBubbles), (std::vector<std::string>{"off", "rayleigh_plesset", "keller_miksis"}));
  EXPECT_EQ(keywords(EffectSlot::kAcoustic), (std::vector<std::string>{"off", "linear", "nonlinear"}));
  EXPECT_EQ(keywords(EffectSlot::kDem), (std::vector<std::string>{"off", "on"}));
  EXPECT_EQ(keywords(EffectSlot::kTangentialContact), (std::vector<std::string>{"none", "thornton_yin"}));
  const auto normal = keywords(EffectSlot::kNormalContact);
  ASSERT_GE(normal.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(normal.begin(), normal.begin() + 4),
            (std::vector<std::string>{"auto", "hertz", "jkr", "dmt"}));
  // Every normal law but "auto" carries its kernels.
  for (const EffectModel* m : registry.slot(EffectSlot::kNormalContact)) {
    if (m->keyword == "auto") continue;
    ASSERT_NE(m->normal_law, nullptr) << m->keyword;
    EXPECT_EQ(m->normal_law->keyword, m->keyword);
    EXPECT_NE(m->normal_law->run_system, nullptr);
  }
  // What a model declares it adds: JKR acts beyond contact (the neck
  // holds in tension) and rests at delta_0 > 0; Hertz does neither.
  const dem::Material material = dem_material(Scene{});
  const double r = Scene{}.particles.radius_m;
  const double mass = material.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const auto pair = dem::make_pair_properties(r, r, mass, mass, material, material);
  const auto* jkr = registry.find(EffectSlot::kNormalContact, "jkr")->normal_law;
  const auto* hertz = registry.find(EffectSlot::kNormalContact, "hertz")->normal_law;
  EXPECT_LT(jkr->interaction_overlap_m(pair), 0.0);
  EXPECT_GT(jkr->rest_overlap_m(pair), 0.0);
  EXPECT_EQ(hertz->interaction_overlap_m(pair), 0.0);
  EXPECT_EQ(hertz->rest_overlap_m(pair), 0.0);
  // The bubble models' validity ranges are the registry's.
  EXPECT_DOUBLE_EQ(registry.find(EffectSlot::kBubbles, "rayleigh_plesset")->valid_wall_mach, 0.1);
  EXPECT_DOUBLE_EQ(registry.find(EffectSlot::kBubbles, "keller_miksis")->valid_wall_mach, 0.3);
  // What a force reads: drag the fluid's velocity, the pressure-gradient
  // force its acceleration, acoustic_flow the sound's velocity.
  EXPECT_TRUE(registry.find(EffectSlot::kFluidForces, "drag")->reads & reads::kFluidVelocity);
  EXPECT_TRUE(registry.find(EffectSlot::kFluidForces, "pressure_gradient")->reads & reads::kFluidAcceleration);
  EXPECT_TRUE(registry.find(EffectSlot::kFluidForces, "acoustic_flow")->reads & reads::kAcousticVelocity);
  // The wave solver's step is bounded by its scheme's stability limit.
  EXPECT_FALSE(registry.find(EffectSlot::kAcoustic, "linear")->time_step_limit.empty());
  EXPECT_TRUE(registry.find(EffectSlot::kAcoustic, "off")->time_step_limit.empty());
}

TEST(EffectRegistry, RefusesATakenKeywordAndAModelWithoutItsKernels) {
  auto& registry = EffectRegistry::instance();
  EXPECT_THROW(registry.add({.slot = EffectSlot::kNormalContact, .keyword = "jkr",
                             .normal_law = &linear_spring_entry()}),
               std::invalid_argument);
  EXPECT_THROW(registry.add({.slot = EffectSlot::kNormalContact, .keyword = "test_no_kernel"}), std::invalid_argument);
  EXPECT_THROW(registry.add({.slot = EffectSlot::kBubbles, .keyword = "test_bubble"}), std::invalid_argument);
  EXPECT_EQ(registry.find(EffectSlot::kNormalContact, "test_no_kernel"), nullptr);
}

TEST(EffectPlan, ResolvesKeywordsIntoStagesAndModels) {
  Scene s;  // defaults: a single RP bubble
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  EffectPlan plan = plan_effects(s);
  EXPECT_TRUE(plan.single_bubble);
  EXPECT_FALSE(plan.acoustic_stage || plan.bubble_field || plan.dem || plan.coupled);
  EXPECT_EQ(plan.bubble_model, BubbleModel::kRayleighPlesset);
  EXPECT_EQ(plan.effects, (std::vector<std::string>{"bubbles=rayleigh_plesset", "drive=harmonic"}));

  // The coupled scene; "auto" becomes JKR for the paper's SiC (Tabor > 1).
  Scene c;
  c.effects.acoustic = "nonlinear";
  c.effects.bubbles = "keller_miksis";
  c.effects.dem = "on";
  c.effects.fluid_forces = {"drag", "acoustic_flow"};
  c.clusters.present = true;
  plan = plan_effects(c);
  EXPECT_TRUE(plan.acoustic_stage && plan.bubble_field && plan.dem && plan.coupled);
  EXPECT_FALSE(plan.single_bubble);
  EXPECT_EQ(plan.acoustic, AcousticModel::kNonlinear);
  EXPECT_EQ(plan.bubble_model, BubbleModel::kKellerMiksis);
  EXPECT_EQ(plan.normal_law, EffectRegistry::instance().find(EffectSlot::kNormalContact, "jkr")->normal_law);
  EXPECT_EQ(plan.tangential, dem::TangentialLaw::kThorntonYin);
  EXPECT_TRUE(plan.fluid_forces.has(dem::FluidForce::kDrag));
  EXPECT_TRUE(plan.fluid_forces.has(dem::FluidForce::kAcousticFlow));
  EXPECT_FALSE(plan.fluid_forces.has(dem::FluidForce::kPressureGradient));
  EXPECT_EQ(plan.pulse, PulseSource::kAcousticTrace);

  // A crucible seeded with no bubbles: the model is chosen (its numerics
  // are checked) but no bubble field runs.
  c.effects.dem = "off";
  c.effects.fluid_forces.clear();
  c.bubbles.number_density_per_m3 = 0;
  plan = plan_effects(c);
  EXPECT_TRUE(plan.bubble_model.has_value());
  EXPECT_FALSE(plan.bubble_field);
}

TEST(EffectPlan, NamesTheFieldAndTheValidKeywordsOfAnUnknownModel) {
  Scene s;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.effects.bubbles = "gilmore";
  FieldViolations out;
  plan_effects(s, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].field, "effects.bubbles");
  EXPECT_EQ(out[0].value, "gilmore");
  EXPECT_EQ(out[0].valid_range, "one of [off, rayleigh_plesset, keller_miksis]");
  EXPECT_THROW(plan_effects(s), std::invalid_argument);

  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.fluid_forces = {"drag", "lift", "drag"};
  s.pulse.signal = Pulse::Signal::kConstant;
  s.clusters.present = true;
  out.clear();
  plan_effects(s, &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].field, "effects.fluid_forces[1]");
  EXPECT_EQ(out[1].field, "effects.fluid_forces[2]");
  EXPECT_EQ(out[1].valid_range, "each force once");
}

TEST(EffectPlan, ANeedTheSceneDoesNotMeetIsRefusedWithTheReason) {
  Scene s;  // a bubble model needs a pressure: no drive, no wave solver
  FieldViolations out;
  plan_effects(s, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].field, "drive");
  // acoustic_flow needs the coupled scene and a force that carries it.
  Scene d;
  d.effects.bubbles = "off";
  d.effects.dem = "on";
  d.clusters.present = true;
  d.pulse.signal = Pulse::Signal::kConstant;
  d.effects.fluid_forces = {"acoustic_flow"};
  out.clear();
  plan_effects(d, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].valid_range, "with effects.acoustic on and clusters");
}

TEST(TestOnlyNormalLaw, IsValidatedCostedRunAndRecordedLikeABuiltInLaw) {
  register_linear_spring();
  // Validation names it among the valid laws.
  Scene bad = head_on_impact("no_such_law", 0.5);
  const FieldViolations problems = prepare_scene(bad);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems.front().valid_range.find("test_linear_spring"), std::string::npos) << problems.front().valid_range;

  const double speed = 0.5;
  Scene s = head_on_impact("test_linear_spring", speed);
  ASSERT_TRUE(prepare_scene(s).empty());
  const EffectPlan plan = plan_effects(s);
  ASSERT_EQ(plan.normal_law, &linear_spring_entry());
  const CostEstimate cost = estimate_cost(s, 1);
  EXPECT_GT(cost.dem_steps, 0);

  test_support::MemorySink sink;
  RunControl control;
  const RunReport report = run_simulation(s, sink, control);
  EXPECT_EQ(report.effects,
            (std::vector<std::string>{"dem=on", "normal_contact=test_linear_spring", "tangential_contact=none"}));
  EXPECT_EQ(sink.effects(), report.effects);

  // A linear spring conserves energy: equal spheres leave with their
  // speeds reversed (to the integrator's O((w dt)^2), here ~1e-3), and the
  // contact lasts pi sqrt(m*/k).
  const auto& v = sink.frames("particles/velocity");
  ASSERT_EQ(v.frame_count(), 1u);
  const auto last = v.frame(0);
  EXPECT_NEAR(last[0], -speed, 5e-3 * speed);
  EXPECT_NEAR(last[3], speed, 5e-3 * speed);
  EXPECT_NEAR(last[1], 0.0, 1e-9);
  // The contact lasted the spring's pi sqrt(m*/k) (a Hertz contact of
  // this impact lasts 2.87 (m*^2 / (R* E*^2 v))^(1/5) = 1.4e-8 s, not 2.0e-8), so the law that ran was this one.
  const auto& x = sink.frames("particles/position").frame(0);
  const double m = s.particles.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * std::pow(s.particles.radius_m, 3);
  const double contact_time = std::numbers::pi * std::sqrt(0.5 * m / LinearSpringNormal::kStiffnessNPerM);
  const double gap = 0.2e-6;
  const double approach_time = gap / (2 * speed);
  // Centre of particle a at the end: it moved +v until contact, sat in the
  // contact (its centre returns where it started touching), then -v.
  const double expected_x = -(s.particles.radius_m) - speed * (s.end_time_s - approach_time - contact_time);
  // Within a step of the contact's start and end (v dt = 1e-10 m).
  EXPECT_NEAR(x[0], expected_x, speed * 2 * rayleigh_time_s(s.particles) * s.numerics.dem.time_step_fraction)
      << "end position " << x[0] << ", expected " << expected_x;
}

}  // namespace
}  // namespace sonodem

#include "imualign/sweep/sweep_parameters.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "imualign/core/error.h"

namespace imualign {
namespace {

using Setup = SweepUnitSetup;
constexpr double kInf = std::numeric_limits<double>::infinity();

double number(const SweepValue& v) {
  return std::get<double>(v);
}
const std::string& name(const SweepValue& v) {
  return std::get<std::string>(v);
}

class Registry {
 public:
  std::vector<SweepParameterSpec> specs;

  template <typename Field>
  void real(std::string key, std::string unit, double lo, double hi, std::string group, std::string description,
            Field field) {
    SweepParameterSpec s{std::move(key),   SweepValueKind::real,   {},     lo, hi, std::move(unit),
                         std::move(group), std::move(description), nullptr};
    s.apply = [field](Setup& setup, const SweepValue& v) { field(setup) = number(v); };
    specs.push_back(std::move(s));
  }

  template <typename Field>
  void integer(std::string key, std::string unit, double lo, double hi, std::string group, std::string description,
               Field field) {
    SweepParameterSpec s{std::move(key),   SweepValueKind::integer, {},     lo, hi, std::move(unit),
                         std::move(group), std::move(description),  nullptr};
    s.apply = [field](Setup& setup, const SweepValue& v) { field(setup) = static_cast<int>(number(v)); };
    specs.push_back(std::move(s));
  }

  template <typename Field>
  void boolean(std::string key, std::string group, std::string description, Field field) {
    SweepParameterSpec s{std::move(key),
                         SweepValueKind::boolean,
                         {"true", "false"},
                         -kInf,
                         kInf,
                         "",
                         std::move(group),
                         std::move(description),
                         nullptr};
    s.apply = [field](Setup& setup, const SweepValue& v) { field(setup) = name(v) == "true"; };
    specs.push_back(std::move(s));
  }

  void choice(std::string key, std::vector<std::string> choices, std::string group, std::string description,
              std::function<void(Setup&, const std::string&)> apply) {
    SweepParameterSpec s{std::move(key),
                         SweepValueKind::choice,
                         std::move(choices),
                         -kInf,
                         kInf,
                         "",
                         std::move(group),
                         std::move(description),
                         nullptr};
    s.apply = [apply = std::move(apply)](Setup& setup, const SweepValue& v) { apply(setup, name(v)); };
    specs.push_back(std::move(s));
  }

  /// A UniformRange field: `key` fixes it to one value (min = max), `key.min` / `key.max` move one end.
  template <typename Field>
  void range(const std::string& key, const std::string& unit, double lo, double hi, const std::string& description,
             Field field) {
    SweepParameterSpec s{
        key,    SweepValueKind::real, {}, lo, hi, unit, "phantom", description + " (fixes the range to one value)",
        nullptr};
    s.apply = [field](Setup& setup, const SweepValue& v) { field(setup).min = field(setup).max = number(v); };
    specs.push_back(std::move(s));
    real(key + ".min", unit, lo, hi, "phantom", description + ", lower end",
         [field](Setup& x) -> double& { return field(x).min; });
    real(key + ".max", unit, lo, hi, "phantom", description + ", upper end",
         [field](Setup& x) -> double& { return field(x).max; });
  }
};

// One field of a phantom section S (geometry, knee, limb, excitation, noise), registered as "<section>.<key>":
// a number (double) or a drawn interval (UniformRange, swept as one value or by its ends).
template <typename S, typename V = double>
struct RealField {
  const char* key;
  V S::*field;
  const char* unit;
  double lo, hi;
  const char* description;
};

template <typename S, typename V, std::size_t N>
void add_real_fields(Registry& r, const std::string& section_name, S PhantomConfig::*section,
                     const RealField<S, V> (&fields)[N]) {
  for (const RealField<S, V>& f : fields) {
    auto ref = [section, m = f.field](Setup& s) -> V& { return (s.phantom.*section).*m; };
    if constexpr (std::is_same_v<V, UniformRange>)
      r.range(section_name + "." + f.key, f.unit, f.lo, f.hi, f.description, ref);
    else
      r.real(section_name + "." + f.key, f.unit, f.lo, f.hi, "phantom", f.description, ref);
  }
}

Registry build_registry() {
  Registry r;
  // Study and protocol factors: a swept factor replaces that factor's levels in the phantom's trial design.
  r.real("rom_deg", "deg", 1.0, 160.0, "study", "flexion range of every trial (replaces the design's RoM levels)",
         [](Setup& s) -> double& {
           s.phantom.rom_deg.assign(1, 0.0);
           return s.phantom.rom_deg.front();
         });
  r.choice("plane", {"vertical", "horizontal", "mixed"}, "study",
           "movement plane of every trial (replaces the design's plane levels)",
           [](Setup& s, const std::string& v) { s.planes.assign(1, *parse_plane(v)); });
  r.choice("excitation", {"slow", "fast", "mixed"}, "study",
           "excitation of every trial (replaces the design's excitation levels)",
           [](Setup& s, const std::string& v) { s.excitations.assign(1, *parse_excitation(v)); });
  r.integer("windows.length", "samples", 2, 1e9, "study", "samples per window",
            [](Setup& s) -> int& { return s.phantom.windows.length; });
  r.integer("windows.count", "-", 1, 1e6, "study", "consecutive windows per trial",
            [](Setup& s) -> int& { return s.phantom.windows.count; });
  r.integer("windows.offset", "samples", 0, 1e9, "study", "first sample of the first window",
            [](Setup& s) -> int& { return s.phantom.windows.offset; });
  r.real("trial_duration_s", "s", 1.0, 3600, "study", "length of every trial",
         [](Setup& s) -> double& { return s.phantom.trial_duration_s; });
  r.real("sample_rate_hz", "Hz", 1, 10000, "study", "IMU and optical sample rate",
         [](Setup& s) -> double& { return s.phantom.sample_rate_hz; });
  r.choice("side", {"left", "right"}, "study", "leg of the specimen",
           [](Setup& s, const std::string& v) { s.phantom.side = *parse_side(v); });

  // Phantom: geometry.
  const RealField<PhantomGeometry, UniformRange> geometry_ranges_0[] = {
      {"femur_length_m", &PhantomGeometry::femur_length_m, "m", 0.2, 0.7, "femur length |FHC - femur origin|"},
      {"tibia_length_m", &PhantomGeometry::tibia_length_m, "m", 0.2, 0.7, "tibia length |tibia origin - TAC|"},
      {"femur_condyle_width_m", &PhantomGeometry::femur_condyle_width_m, "m", 0.01, 0.12, "|FMCC - FLCC|"},
      {"tibia_condyle_width_m", &PhantomGeometry::tibia_condyle_width_m, "m", 0.01, 0.12, "|TMCC - TLCC|"},
  };
  add_real_fields(r, "geometry", &PhantomConfig::geometry, geometry_ranges_0);
  r.real("geometry.condyle_line_tilt_max_deg", "deg", 0, 45, "phantom", "frontal tilt of the condyle line against I",
         [](Setup& s) -> double& { return s.phantom.geometry.condyle_line_tilt_max_deg; });
  const RealField<PhantomGeometry, UniformRange> geometry_ranges_1[] = {
      {"joint_gap_m", &PhantomGeometry::joint_gap_m, "m", 0.0, 0.1, "femur origin to tibia origin at full extension"},
      {"ct_flexion_deg", &PhantomGeometry::ct_flexion_deg, "deg", 0.0, 90.0, "knee flexion at the CT scan"},
      {"femur_pin_height_m", &PhantomGeometry::femur_pin_height_m, "m", 0.0, 0.5, "femur pin along +K from the femur origin"},
      {"tibia_pin_height_m", &PhantomGeometry::tibia_pin_height_m, "m", 0.0, 0.5, "tibia pin along -K from the tibia origin"},
      {"cluster_distance_m", &PhantomGeometry::cluster_distance_m, "m", 0.0, 0.5, "bone axis to cluster centre along the pin"},
      {"imu_distance_m", &PhantomGeometry::imu_distance_m, "m", 0.0, 0.5, "bone axis to IMU centre along the pin"},
  };
  add_real_fields(r, "geometry", &PhantomConfig::geometry, geometry_ranges_1);
  r.real("geometry.cluster_size_m", "m", 0.005, 0.5, "phantom", "marker to cluster centre",
         [](Setup& s) -> double& { return s.phantom.geometry.cluster_size_m; });
  r.real("geometry.marker_jitter_m", "m", 0, 0.1, "phantom", "per-coordinate jitter of the marker pattern",
         [](Setup& s) -> double& { return s.phantom.geometry.marker_jitter_m; });
  r.integer("geometry.markers_per_cluster", "-", 3, 4, "phantom", "pin markers per bone",
            [](Setup& s) -> int& { return s.phantom.geometry.markers_per_cluster; });

  // Phantom: knee kinematics.
  const RealField<KneeKinematics> knee[] = {
      {"femur_transverse_offset_deg", &KneeKinematics::femur_transverse_offset_deg, "deg", -45, 45,
       "mechanical vs anatomical flexion axis, transverse plane"},
      {"femur_frontal_offset_deg", &KneeKinematics::femur_frontal_offset_deg, "deg", -45, 45,
       "mechanical vs anatomical flexion axis, frontal plane"},
      {"tibia_sagittal_offset_deg", &KneeKinematics::tibia_sagittal_offset_deg, "deg", -45, 45,
       "mechanical vs anatomical rotation axis, sagittal plane"},
      {"tibia_frontal_offset_deg", &KneeKinematics::tibia_frontal_offset_deg, "deg", -45, 45,
       "mechanical vs anatomical rotation axis, frontal plane"},
      {"internal_rotation_at_110_deg", &KneeKinematics::internal_rotation_at_110_deg, "deg", -45, 45,
       "flexion-coupled tibial internal rotation reached at 110 deg flexion"},
      {"internal_rotation_scale_deg", &KneeKinematics::internal_rotation_scale_deg, "deg", 1e-3, 1000,
       "flexion over which the internal-rotation coupling saturates"},
      {"adduction_at_110_deg", &KneeKinematics::adduction_at_110_deg, "deg", -45, 45,
       "linear varus coupling at 110 deg flexion"},
      {"internal_rotation_rms_deg", &KneeKinematics::internal_rotation_rms_deg, "deg", 0, 45,
       "independent band-limited axial rotation, RMS"},
      {"adduction_rms_deg", &KneeKinematics::adduction_rms_deg, "deg", 0, 45,
       "independent band-limited ab/adduction, RMS"},
      {"rollback_at_110_m", &KneeKinematics::rollback_at_110_m, "m", 0, 0.1,
       "posterior femoral roll-back at 110 deg flexion"},
      {"extension_deg", &KneeKinematics::extension_deg, "deg", -20, 90, "flexion at the extended end of every cycle"},
      {"flexion_jitter_rms_deg", &KneeKinematics::flexion_jitter_rms_deg, "deg", 0, 45,
       "band-limited deviation from the commanded flexion profile, RMS"},
  };
  add_real_fields(r, "knee", &PhantomConfig::knee, knee);
  r.range("knee.secondary_band_hz", "Hz", 0.0, 50.0, "frequency band of the independent secondary components",
          [](Setup& s) -> UniformRange& { return s.phantom.knee.secondary_band_hz; });

  // Phantom: whole-limb motion.
  const RealField<LimbMotion> limb[] = {
      {"hip_flexion_coupling", &LimbMotion::hip_flexion_coupling, "-", -2, 2,
       "hip flexion per unit knee flexion (both bones move)"},
      {"hip_flexion_rms_deg", &LimbMotion::hip_flexion_rms_deg, "deg", 0, 90, "independent hip flexion, RMS"},
      {"hip_abduction_rms_deg", &LimbMotion::hip_abduction_rms_deg, "deg", 0, 90, "out-of-plane hip ab/adduction, RMS"},
      {"hip_rotation_rms_deg", &LimbMotion::hip_rotation_rms_deg, "deg", 0, 90, "out-of-plane hip axial rotation, RMS"},
      {"hip_translation_rms_m", &LimbMotion::hip_translation_rms_m, "m", 0, 1, "hip-centre translation per axis, RMS"},
      {"plane_tilt_max_deg", &LimbMotion::plane_tilt_max_deg, "deg", 0, 90,
       "fixed planes: tilt of the flexion axis from horizontal/vertical"},
      {"mixed_plane_amplitude_deg", &LimbMotion::mixed_plane_amplitude_deg, "deg", 0, 180,
       "mixed plane: re-orientation amplitude"},
      {"mixed_plane_period_s", &LimbMotion::mixed_plane_period_s, "s", 1e-3, 3600,
       "mixed plane: re-orientation period"},
  };
  add_real_fields(r, "limb", &PhantomConfig::limb, limb);
  r.range("limb.band_hz", "Hz", 0.0, 50.0, "frequency band of the limb components",
          [](Setup& s) -> UniformRange& { return s.phantom.limb.band_hz; });

  // Phantom: excitation.
  const RealField<ExcitationProfile> excitation[] = {
      {"slow_rate_rad_s", &ExcitationProfile::slow_rate_rad_s, "rad/s", 1e-3, 50,
       "target mean angular-velocity norm per sensor, slow"},
      {"fast_rate_rad_s", &ExcitationProfile::fast_rate_rad_s, "rad/s", 1e-3, 50,
       "target mean angular-velocity norm per sensor, fast"},
      {"rate_modulation", &ExcitationProfile::rate_modulation, "-", 0, 1, "relative modulation of the phase rate, RMS"},
      {"mixed_transition_s", &ExcitationProfile::mixed_transition_s, "s", 0, 60,
       "mixed: transition between slow and fast periods"},
      {"rest_s", &ExcitationProfile::rest_s, "s", 0, 60, "still limb at the start of every trial"},
      {"ramp_s", &ExcitationProfile::ramp_s, "s", 0, 60, "smooth start after the rest"},
  };
  add_real_fields(r, "excitation", &PhantomConfig::excitation, excitation);
  r.range("excitation.modulation_band_hz", "Hz", 0.0, 50.0, "band of the phase-rate modulation",
          [](Setup& s) -> UniformRange& { return s.phantom.excitation.modulation_band_hz; });
  r.range("excitation.mixed_period_s", "s", 0.01, 3600, "mixed: duration of each slow or fast period",
          [](Setup& s) -> UniformRange& { return s.phantom.excitation.mixed_period_s; });

  // Phantom: measurement noise.
  const RealField<PhantomNoise> noise[] = {
      {"gyro_noise_density_rad_s_sqrt_hz", &PhantomNoise::gyro_noise_density_rad_s_sqrt_hz, "rad/s/sqrt(Hz)", 0, 1,
       "gyroscope white-noise density"},
      {"gyro_bias_max_rad_s", &PhantomNoise::gyro_bias_max_rad_s, "rad/s", 0, 1,
       "gyroscope bias per axis, uniform in +-max"},
      {"acc_noise_density_m_s2_sqrt_hz", &PhantomNoise::acc_noise_density_m_s2_sqrt_hz, "m/s^2/sqrt(Hz)", 0, 10,
       "accelerometer white-noise density"},
      {"acc_bias_max_m_s2", &PhantomNoise::acc_bias_max_m_s2, "m/s^2", 0, 10,
       "accelerometer bias per axis, uniform in +-max"},
      {"marker_noise_m", &PhantomNoise::marker_noise_m, "m", 0, 0.05, "marker white noise per coordinate"},
      {"gap_rate_per_s", &PhantomNoise::gap_rate_per_s, "1/s", 0, 100, "marker gaps per marker per second"},
      {"ct_landmark_noise_m", &PhantomNoise::ct_landmark_noise_m, "m", 0, 0.05, "CT landmark noise per coordinate"},
      {"ct_marker_noise_m", &PhantomNoise::ct_marker_noise_m, "m", 0, 0.05, "CT pin-marker noise per coordinate"},
  };
  add_real_fields(r, "noise", &PhantomConfig::noise, noise);
  r.integer("noise.gap_min_samples", "samples", 1, 1e6, "phantom", "shortest marker gap",
            [](Setup& s) -> int& { return s.phantom.noise.gap_min_samples; });
  r.integer("noise.gap_max_samples", "samples", 1, 1e6, "phantom", "longest marker gap",
            [](Setup& s) -> int& { return s.phantom.noise.gap_max_samples; });

  // Pipeline options (the `pipeline:` section of study.yaml).
  r.choice("alignment", {"pooled", "per_trial"}, "pipeline", "sensor-to-cluster alignment over all trials or per trial",
           [](Setup& s, const std::string& v) {
             s.pipeline.alignment_mode = v == "pooled" ? AlignmentMode::pooled : AlignmentMode::per_trial;
           });
  r.boolean("remove_bias", "pipeline", "subtract the alignment stage's gyroscope bias before the models",
            [](Setup& s) -> bool& { return s.pipeline.remove_bias; });
  r.integer("tracking.max_gap_samples", "samples", 0, 1e6, "pipeline", "longest marker gap bridged by interpolation",
            [](Setup& s) -> int& { return s.pipeline.tracking.max_gap_samples; });
  r.choice("tracking.interpolation", {"none", "linear", "cubic"}, "pipeline", "marker gap interpolation",
           [](Setup& s, const std::string& v) {
             s.pipeline.tracking.interpolation = v == "none"     ? GapInterpolation::none
                                                 : v == "linear" ? GapInterpolation::linear
                                                                 : GapInterpolation::cubic;
           });
  r.real("alignment_options.cutoff_hz", "Hz", 1e-3, 1e4, "pipeline",
         "cut-off of the zero-phase low-pass on both rate signals",
         [](Setup& s) -> double& { return s.pipeline.alignment.low_pass.cutoff_hz; });
  r.integer("alignment_options.order", "-", 1, 8, "pipeline", "Butterworth order of one pass",
            [](Setup& s) -> int& { return s.pipeline.alignment.low_pass.order; });
  r.boolean("alignment_options.estimate_bias", "pipeline", "estimate a constant gyroscope bias per trial",
            [](Setup& s) -> bool& { return s.pipeline.alignment.estimate_bias; });
  r.integer("alignment_options.max_iterations", "-", 1, 1e6, "pipeline", "alternations of rotation and bias",
            [](Setup& s) -> int& { return s.pipeline.alignment.max_iterations; });
  r.real("alignment_options.tolerance_rad", "rad", 0, 1, "pipeline",
         "rotation change per alternation that stops the alignment",
         [](Setup& s) -> double& { return s.pipeline.alignment.tolerance_rad; });
  r.real("alignment_options.min_rate_rad_s", "rad/s", 0, 100, "pipeline", "optical rate needed for identifiability",
         [](Setup& s) -> double& { return s.pipeline.alignment.min_rate_rad_s; });
  r.choice("hinge.solver", {"gauss_newton", "nlopt"}, "pipeline", "solver of both hinge models",
           [](Setup& s, const std::string& v) {
             s.pipeline.hinge.solver = v == "nlopt" ? HingeSolver::nlopt : HingeSolver::gauss_newton;
           });
  r.integer("hinge.max_iterations", "-", 1, 1e6, "pipeline", "Gauss-Newton iterations per start",
            [](Setup& s) -> int& { return s.pipeline.hinge.max_iterations; });
  r.real("hinge.relative_tolerance", "-", 0, 1, "pipeline", "relative cost decrease that stops the solver",
         [](Setup& s) -> double& { return s.pipeline.hinge.relative_tolerance; });
  r.real("hinge.armijo_c1", "-", 1e-12, 0.5, "pipeline", "sufficient-decrease constant of the line search",
         [](Setup& s) -> double& { return s.pipeline.hinge.armijo_c1; });
  r.integer("hinge.max_backtracks", "-", 0, 1000, "pipeline", "step halvings before the line search gives up",
            [](Setup& s) -> int& { return s.pipeline.hinge.max_backtracks; });
  r.real("hinge.cross_guard", "rad/s", 0, 1, "pipeline", "|omega x j| below which a Jacobian row is zero (Eq. 2)",
         [](Setup& s) -> double& { return s.pipeline.hinge.cross_guard; });
  r.real("hinge.distinct_minimum_deg", "deg", 0, 180, "pipeline", "femur-axis angle that makes two minima distinct",
         [](Setup& s) -> double& { return s.pipeline.hinge.distinct_minimum_deg; });
  r.integer("hinge.multi_starts", "-", 1, 1000, "pipeline", "deterministic starting points",
            [](Setup& s) -> int& { return s.pipeline.hinge.multi_starts; });
  r.real("hinge.min_rate_rad_s", "rad/s", 0, 100, "pipeline", "relative rate RMS needed for identifiability",
         [](Setup& s) -> double& { return s.pipeline.hinge.min_rate_rad_s; });
  r.integer("two_axes.block_size", "samples", 1, 1e6, "pipeline", "samples per update of the two-axes model",
            [](Setup& s) -> int& { return s.pipeline.two_axes.block_size; });
  r.real("two_axes.low_pass_gain", "-", 1e-6, 1, "pipeline", "first-order low-pass gain on the axis estimate",
         [](Setup& s) -> double& { return s.pipeline.two_axes.low_pass_gain; });
  r.real("two_axes.min_rate_rad_s", "rad/s", 0, 100, "pipeline", "relative rate below which a sample is skipped",
         [](Setup& s) -> double& { return s.pipeline.two_axes.min_rate_rad_s; });
  r.real("two_axes.min_remainder_rate_rad_s", "rad/s", 0, 100, "pipeline",
         "remainder rate below which a sample is skipped for k",
         [](Setup& s) -> double& { return s.pipeline.two_axes.min_remainder_rate_rad_s; });
  return r;
}

}  // namespace

const std::vector<SweepParameterSpec>& sweep_parameters() {
  static const std::vector<SweepParameterSpec> specs = build_registry().specs;
  return specs;
}

const SweepParameterSpec* find_sweep_parameter(std::string_view key) {
  for (const auto& s : sweep_parameters())
    if (s.key == key) return &s;
  return nullptr;
}

std::string check_sweep_value(const SweepParameterSpec& spec, const SweepValue& value) {
  if (spec.kind == SweepValueKind::choice || spec.kind == SweepValueKind::boolean) {
    const std::string* s = std::get_if<std::string>(&value);
    std::string allowed;
    for (const auto& c : spec.choices) allowed += (allowed.empty() ? "" : ", ") + c;
    if (!s || std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end())
      return fmt::format("expected one of {}, found '{}'", allowed, to_string(value));
    return {};
  }
  const double* v = std::get_if<double>(&value);
  if (!v) return fmt::format("expected a number, found '{}'", to_string(value));
  if (spec.kind == SweepValueKind::integer && std::floor(*v) != *v)
    return fmt::format("expected an integer, found {}", to_string(value));
  if (!(*v >= spec.min && *v <= spec.max))
    return fmt::format("expected a value in [{}, {}]{}, found {}", to_string(spec.min), to_string(spec.max),
                       spec.unit.empty() || spec.unit == "-" ? "" : " " + spec.unit, to_string(value));
  return {};
}

SweepUnitSetup sweep_unit_setup(const SweepPlan& plan, const SweepCell& cell) {
  SweepUnitSetup setup;
  setup.phantom = phantom_preset(plan.preset);
  if (!plan.models.empty()) setup.models = plan.models;
  for (const auto& [key, value] : cell.values) find_sweep_parameter(key)->apply(setup, value);
  std::string where;
  for (const auto& [key, value] : cell.values)
    where += fmt::format("{}{}={}", where.empty() ? "" : ", ", key, to_string(value));
  try {
    setup.phantom.validate();
    setup.pipeline.validate();
    setup.pipeline.alignment.low_pass.validate(setup.phantom.sample_rate_hz);
    const WindowSpec& w = setup.phantom.windows;
    const double needed = w.offset + static_cast<double>(w.count) * w.length;
    const double samples = std::floor(setup.phantom.trial_duration_s * setup.phantom.sample_rate_hz + 0.5);
    if (needed > samples)
      throw InputError(fmt::format(
          "{} windows of {} samples from sample {} need {} samples, but trials have {} "
          "({} s at {} Hz); raise trial_duration_s or shorten the windows",
          w.count, w.length, w.offset, needed, samples, setup.phantom.trial_duration_s, setup.phantom.sample_rate_hz));
  } catch (const InputError& e) {
    throw InputError(plan.file, 0,
                     fmt::format("cell {} ({}): {}", cell.index, where.empty() ? "base preset" : where, e.message()));
  }
  return setup;
}

}  // namespace imualign

#include "evaluators/exoskeleton/arm_analyses.hpp"

#include <cmath>
#include <numbers>

#include "evaluators/monte_carlo.hpp"
#include "problems/common/mobility.hpp"
#include "problems/common/quintic.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;
constexpr char kAxes[] = "xyz";

ArmJoints ToDh(const ArmJoints& anatomical) {
  ArmJoints q;
  for (int i = 0; i < kArmJoints; ++i) q[i] = ArmJointTable()[i].zero + anatomical[i];
  return q;
}

ArmJoints StartPosture() {
  ArmJoints q;
  for (int i = 0; i < kArmJoints; ++i) q[i] = ArmJointTable()[i].zero;
  return q;
}

class Workspace final : public Analysis {
 public:
  explicit Workspace(const Settings& s)
      : samples_(WholeSetting(s, "samples", 1)), seed_(static_cast<std::uint64_t>(WholeSetting(s, "seed", 0))) {}

  AnalysisOutput Run(std::span<const double> p) const override {
    const ArmDimensions dims = ArmFrom(p);
    std::vector<Eigen::Vector3d> handle(samples_), wrist(samples_);
    ForEachSample(samples_, seed_, [] { return ArmPose{}; }, [&](long long i, CounterRng& rng, ArmPose& pose) {
      ArmJoints anatomical;
      for (int j = 0; j < kArmJoints; ++j) anatomical[j] = rng.Uniform(ArmJointTable()[j].lower, ArmJointTable()[j].upper);
      ArmForwardKinematics(dims, ToDh(anatomical), pose);
      handle[i] = pose.handle.translation();
      wrist[i] = pose.wrist;
    });
    ArmPose start;
    ArmForwardKinematics(dims, StartPosture(), start);
    AnalysisTable table{"points", {"x_mm", "y_mm", "z_mm", "wrist_x_mm", "wrist_y_mm", "wrist_z_mm"}, {}};
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-INFINITY), lo = Eigen::Vector3d::Constant(INFINITY);
    for (long long i = 0; i < samples_; ++i) {
      table.rows.push_back({handle[i].x() / kMm, handle[i].y() / kMm, handle[i].z() / kMm, wrist[i].x() / kMm,
                            wrist[i].y() / kMm, wrist[i].z() / kMm});
      hi = hi.cwiseMax(handle[i]);
      lo = lo.cwiseMin(handle[i]);
    }
    AnalysisOutput out;
    for (int k = 0; k < 3; ++k) {
      const std::string a(1, kAxes[k]);
      out.values.emplace_back("max_" + a + "_from_base_mm", hi[k] / kMm);
      out.values.emplace_back("min_" + a + "_from_base_mm", lo[k] / kMm);
      out.values.emplace_back("max_" + a + "_from_gh_mm", (hi[k] - start.gh_centre[k]) / kMm);
      out.values.emplace_back("min_" + a + "_from_gh_mm", (lo[k] - start.gh_centre[k]) / kMm);
    }
    for (int k = 0; k < 3; ++k) out.values.emplace_back(std::string("gh_centre_") + kAxes[k] + "_mm", start.gh_centre[k] / kMm);
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  long long samples_;
  std::uint64_t seed_;
};

class Trajectory final : public Analysis {
 public:
  explicit Trajectory(const Settings& s)
      : start_(s.at("start")), end_(s.at("end")), duration_(s.at("duration")[0]), samples_(WholeSetting(s, "samples", 2)) {
    if (!(duration_ > 0)) throw SettingError("duration", "duration must be > 0");
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const ArmDimensions dims = ArmFrom(p);
    std::vector<QuinticSegment> joints;
    for (int i = 0; i < kArmJoints; ++i) joints.emplace_back(QuinticState{start_[i], 0, 0}, QuinticState{end_[i], 0, 0}, duration_);
    AnalysisTable table{"trajectory", {"t_s"}, {}};
    for (const char* what : {"q", "qd", "qdd"}) {
      for (int i = 0; i < kArmJoints; ++i) {
        table.columns.push_back(std::string(what) + std::to_string(i + 1) +
                                (what[1] == 0 ? "_deg" : what[2] == 0 ? "_deg_s" : "_deg_s2"));
      }
    }
    for (const char* c : {"handle_x_mm", "handle_y_mm", "handle_z_mm", "wrist_x_mm", "wrist_y_mm", "wrist_z_mm"}) {
      table.columns.push_back(c);
    }
    std::array<double, kArmJoints> vmax{}, amax{};
    bool in_range = true;
    ArmPose pose;
    for (int k = 0; k <= samples_; ++k) {
      const double t = duration_ * k / samples_;
      std::vector<double> row{t};
      ArmJoints q;
      std::array<QuinticState, kArmJoints> st;
      for (int i = 0; i < kArmJoints; ++i) {
        st[i] = joints[i].At(t);
        q[i] = st[i].position;
        vmax[i] = std::max(vmax[i], std::abs(st[i].velocity));
        amax[i] = std::max(amax[i], std::abs(st[i].acceleration));
        const AnatomicalJoint& j = ArmJointTable()[i];
        in_range = in_range && q[i] - j.zero >= j.lower - 1e-9 && q[i] - j.zero <= j.upper + 1e-9;
      }
      for (int i = 0; i < kArmJoints; ++i) row.push_back(st[i].position / kDeg);
      for (int i = 0; i < kArmJoints; ++i) row.push_back(st[i].velocity / kDeg);
      for (int i = 0; i < kArmJoints; ++i) row.push_back(st[i].acceleration / kDeg);
      ArmForwardKinematics(dims, q, pose);
      for (int a = 0; a < 3; ++a) row.push_back(pose.handle.translation()[a] / kMm);
      for (int a = 0; a < 3; ++a) row.push_back(pose.wrist[a] / kMm);
      table.rows.push_back(row);
    }
    AnalysisOutput out;
    for (int i = 0; i < kArmJoints; ++i) {
      out.values.emplace_back("peak_speed_joint" + std::to_string(i + 1) + "_deg_s", vmax[i] / kDeg);
    }
    for (int i = 0; i < kArmJoints; ++i) {
      out.values.emplace_back("peak_acceleration_joint" + std::to_string(i + 1) + "_deg_s2", amax[i] / kDeg);
    }
    out.values.emplace_back("within_mechanism_ranges", in_range ? 1.0 : 0.0);
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  std::vector<double> start_, end_;
  double duration_;
  int samples_;
};

// Eq. 2 for the shoulder loop and the whole system; the counts are the study's settings.
class Mobility final : public Analysis {
 public:
  explicit Mobility(const Settings& s) {
    for (const char* loop : {"shoulder", "system"}) {
      const std::string l(loop);
      counts_.push_back({l, WholeSetting(s, l + "_mobility", 0), WholeSetting(s, l + "_known_dof", 0),
                         WholeSetting(s, l + "_loops", 0)});
    }
  }
  AnalysisOutput Run(std::span<const double>) const override {
    AnalysisOutput out;
    for (const auto& c : counts_) {
      out.values.emplace_back("passive_dof_" + c.name, PassiveDofNeeded(c.mobility, c.known, c.loops));
    }
    return out;
  }

 private:
  struct Loop {
    std::string name;
    int mobility, known, loops;
  };
  std::vector<Loop> counts_;
};

}  // namespace

ArmDimensions ArmFrom(std::span<const double> p) {
  ArmDimensions d;
  d.base_height = p[0], d.shoulder_offset = p[1], d.clavicle = p[2], d.link_angle = p[3], d.gh_height = p[4];
  d.upper_arm = p[5], d.forearm = p[6], d.elbow_offset = p[7], d.forearm_slider = p[8], d.handle = p[9];
  return d;
}

AnalysisSpec ArmWorkspaceAnalysisSpec() {
  return {"exoskeleton.workspace",
          "Monte-Carlo workspace of the handle, joints uniform in Table 3's mechanism ranges (Fig. 9)",
          "exoskeleton.arm",
          {{"samples", Quantity::kDimensionless, {20000}, "samples (the paper's 20,000)"},
           {"seed", Quantity::kDimensionless, {1}, "seed of the samples"}},
          [](const Settings& s) { return std::make_unique<Workspace>(s); }};
}

AnalysisSpec MobilityAnalysisSpec() {
  return {"exoskeleton.mobility",
          "passive DOF each human-machine closed chain needs (Hunt's formula, Eqs. 1-2)",
          "exoskeleton.arm",
          {{"shoulder_mobility", Quantity::kDimensionless, {4}, "F_s: DOF the shoulder loop must keep"},
           {"shoulder_known_dof", Quantity::kDimensionless, {8}, "f_k of the shoulder loop"},
           {"shoulder_loops", Quantity::kDimensionless, {1}, "independent loops of the shoulder chain"},
           {"system_mobility", Quantity::kDimensionless, {7}, "F_w: DOF the whole system must keep"},
           {"system_known_dof", Quantity::kDimensionless, {15}, "f_k of the whole system"},
           {"system_loops", Quantity::kDimensionless, {2}, "independent loops of the whole system"}},
          [](const Settings& s) { return std::make_unique<Mobility>(s); }};
}

AnalysisSpec ArmTrajectoryAnalysisSpec() {
  // Section 3.3: theta0 = [0, 28 pi/45, -139 pi/180, 0, 0, 0] (the seventh taken as 0) and
  // the end angles, printed theta4 before theta3, assigned by name.
  return {"exoskeleton.trajectory",
          "quintic joint trajectories between two D-H postures, at rest at both ends (Fig. 10)",
          "exoskeleton.arm",
          {{"start", Quantity::kAngle, {0, 112 * kDeg, -139 * kDeg, 0, 0, 0, 0}, "D-H angles at t = 0 (7)"},
           {"end", Quantity::kAngle, {15 * kDeg, 158 * kDeg, -83 * kDeg, 0, 45 * kDeg, 30 * kDeg, 0}, "D-H angles at the end (7)"},
           {"duration", Quantity::kTime, {5.0}, "time to the end posture"},
           {"samples", Quantity::kDimensionless, {500}, "time steps"}},
          [](const Settings& s) { return std::make_unique<Trajectory>(s); }};
}

}  // namespace rehabopt::exoskeleton

#include "evaluators/cable_robot/spatial_analyses.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evaluators/cable_robot/interference_shared.hpp"
#include "evaluators/cable_robot/spatial_evaluators.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_gait.hpp"
#include "problems/cable_robot/tension_distribution.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;
// The most pose checks one workspace analysis may make (samples x orientations): about a
// minute on one core at 1 us each.
constexpr double kMaxPoseChecks = 1e8;

std::vector<double> Grid(const std::vector<double>& interval, int steps) {
  if (steps == 1) return {0.5 * (interval[0] + interval[1])};
  std::vector<double> g(steps);
  for (int k = 0; k < steps; ++k) g[k] = interval[0] + (interval[1] - interval[0]) * k / (steps - 1);
  return g;
}

class Workspace final : public Analysis {
 public:
  Workspace(const Settings& s, const ProblemSpec& problem)
      : shape_(SpatialShapeOf(problem)),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        load_(SpatialLoadOf(s)),
        sample_{s.at("sample_x"), s.at("sample_y"), s.at("sample_z")},
        interference_(SpatialInterferenceModelFrom(s)),
        min_clearance_(s.at("min_clearance")[0]) {
    const std::vector<double>& o = s.at("orientation");
    orientations_.push_back({o[0], o[1], o[2]});
    const int steps = static_cast<int>(WholeValue(s, "orientation_steps"));
    for (double roll : Grid(s.at("region_roll"), steps)) {
      for (double pitch : Grid(s.at("region_pitch"), steps)) {
        for (double yaw : Grid(s.at("region_yaw"), steps)) orientations_.push_back({roll, pitch, yaw});
      }
    }
    // Four workspaces tabulate their positions; every sample is checked at 1 + steps^3
    // orientations at most.
    if (4.0 * static_cast<double>(samples_) > kMaxTableRows) {
      throw SettingError("samples", "samples must be at most " + std::to_string(long(kMaxTableRows / 4)) +
                                        " (four tables of a row per sample), got " + std::to_string(samples_));
    }
    const double checks = static_cast<double>(samples_) * static_cast<double>(orientations_.size());
    if (checks > kMaxPoseChecks) {
      throw SettingError("samples", "samples x (1 + orientation_steps^3) must be at most 10^8 pose checks, got " +
                                        std::to_string(samples_) + " x " + std::to_string(orientations_.size()));
    }
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const SpatialCableRobot robot = SpatialRobotFrom(shape_, p);
    Eigen::Vector3d lo = robot.anchors.rowwise().minCoeff(), hi = robot.anchors.rowwise().maxCoeff();
    for (int k = 0; k < 3; ++k) {
      if (sample_[k][0] != 0 || sample_[k][1] != 0) {
        lo[k] = sample_[k][0], hi[k] = sample_[k][1];
      } else if (!(hi[k] > lo[k])) {
        throw std::invalid_argument(std::string("the anchors have no extent along ") + "xyz"[k] +
                                    " (they lie in one plane): set sample_" + "xyz"[k] + "_mm to the positions to sample");
      }
    }
    std::vector<Eigen::Vector3d> position(samples_);
    // Bits 0 and 1: wrench-feasible at the constant orientation, at every orientation of the
    // grid; bits 2 and 3: free of interference there.
    std::vector<unsigned char> inside(samples_);
    const SpatialInterferenceChecker checker(robot, interference_);
    std::vector<Eigen::Matrix3d> rotations;
    for (const auto& o : orientations_) rotations.push_back(RollPitchYaw(o[0], o[1], o[2]));
    auto free_at = [&](const Eigen::Vector3d& x, std::size_t o) {
      const SpatialInterference f = checker.At(x, rotations[o], min_clearance_);
      return !(f.cables || f.cable_platform || f.obstacle);
    };
    // Each position at its orientations, kLanes at a time: the constant one first, then the
    // grid's until one fails.
    const SpatialLanes lanes(robot, load_.centre, load_.half);
    constexpr int kLanes = SpatialLanes::kLanes;
    ForEachRange(samples_, seed_, 3, [&](long long first, long long last, CounterRng& rng) {
      SpatialLanes::Poses pose{};  // lanes past `count` are computed too: keep them defined
      std::array<bool, kLanes> feasible;
      for (long long i = first; i < last; ++i) {
        Eigen::Vector3d x;
        for (int k = 0; k < 3; ++k) x[k] = rng.Uniform(lo[k], hi[k]);
        position[i] = x;
        bool constant = false, every = true;
        for (std::size_t start = 0; start < orientations_.size() && every; start += kLanes) {
          const int count = static_cast<int>(std::min<std::size_t>(kLanes, orientations_.size() - start));
          for (int l = 0; l < count; ++l) {
            for (int k = 0; k < 3; ++k) pose[k][l] = x[k], pose[3 + k][l] = orientations_[start + l][k];
          }
          lanes.Test(pose, count, feasible);
          for (int l = 0; l < count; ++l) {
            if (start + l == 0) {
              constant = feasible[l];
            } else {
              every = every && feasible[l];
            }
          }
        }
        bool every_free = true;
        for (std::size_t o = 1; o < orientations_.size() && every_free; ++o) every_free = free_at(x, o);
        inside[i] = static_cast<unsigned char>((constant ? 1 : 0) | (every ? 2 : 0) | (free_at(x, 0) ? 4 : 0) |
                                               (every_free ? 8 : 0));
      }
    });
    AnalysisOutput out;
    const double box = (hi - lo).prod();
    out.values.emplace_back("sampled_box_volume_m3", box);
    // Each orientation's workspaces: wrench-feasible (tabulated), interference-free, and both
    // (tabulated).
    const char* names[2] = {"constant_orientation", "total_orientation"};
    for (int w = 0; w < 2; ++w) {
      const unsigned feasible = 1u << w, free = 4u << w;
      const struct {
        std::string name;
        unsigned bits;
        bool table;
      } kinds[] = {{names[w], feasible, true},
                   {std::string(names[w]) + "_free", free, false},
                   {std::string(names[w]) + "_free_feasible", feasible | free, true}};
      for (const auto& k : kinds) {
        AnalysisTable table{k.name, {"x_mm", "y_mm", "z_mm"}, {}};
        long long hits = 0;
        for (long long i = 0; i < samples_; ++i) {
          if ((inside[i] & k.bits) != k.bits) continue;
          ++hits;
          if (k.table) table.rows.push_back({position[i].x() / kMm, position[i].y() / kMm, position[i].z() / kMm});
        }
        const double f = static_cast<double>(hits) / samples_;
        out.values.emplace_back(k.name + "_volume_m3", box * f);
        out.values.emplace_back(k.name + "_volume_se_m3", box * std::sqrt(f * (1 - f) / samples_));
        if (k.table) out.tables.push_back(std::move(table));
      }
    }
    return out;
  }

 private:
  SpatialShape shape_;
  long long samples_;
  std::uint64_t seed_;
  WrenchBox load_;
  std::vector<double> sample_[3];  // [0, 0]: the anchors' extent
  SpatialInterferenceModel interference_;
  double min_clearance_;
  // Roll, pitch, yaw: the constant-orientation workspace's, then the total one's grid.
  std::vector<std::array<double, 3>> orientations_;
};

std::string Cable(const char* what, int i, const char* unit) {
  return std::string(what) + std::to_string(i + 1) + "_" + unit;
}

class Gait final : public Analysis {
 public:
  Gait(const Settings& s, const ProblemSpec& problem)
      : shape_(SpatialShapeOf(problem)), gait_(SpatialGaitOf(s)), body_(s), samples_(static_cast<int>(WholeValue(s, "samples"))) {}

  AnalysisOutput Run(std::span<const double> p) const override {
    const SpatialCableRobot robot = SpatialRobotFrom(shape_, p);
    const int m = robot.num_cables();
    SpatialCableData d(robot);
    AnalysisTable pelvis{"pelvis", {"t_s", "pelvis_x_mm", "pelvis_y_mm", "pelvis_z_mm", "roll_deg", "pitch_deg", "yaw_deg"}, {}};
    AnalysisTable cables{"cables", {"t_s"}, {}};
    for (const char* what : {"l", "v", "T"}) {
      for (int i = 0; i < m; ++i) cables.columns.push_back(Cable(what, i, *what == 'l' ? "mm" : *what == 'v' ? "mm_s" : "N"));
    }
    cables.columns.push_back("margin_N");
    Eigen::VectorXd vmax = Eigen::VectorXd::Zero(m);
    double tmax = 0, tmin = INFINITY, margin = INFINITY;
    int infeasible = 0;
    for (int k = 0; k <= samples_; ++k) {
      const double t = gait_.period * k / samples_;
      const SpatialGaitState g = gait_.At(t);
      if (!InverseKinematics(robot, d, g.position, g.rotation)) {
        throw std::invalid_argument("a cable has zero length along the gait at t = " + std::to_string(t) + " s");
      }
      const Eigen::VectorXd v = CableSpeeds(d, g.velocity, g.omega);
      const TensionResult tr =
          DistributeTensions(Eigen::MatrixXd(d.structure), body_.WrenchAlong(g), robot.t_lower, robot.t_upper);
      pelvis.rows.push_back({t, g.position.x() / kMm, g.position.y() / kMm, g.position.z() / kMm, g.angles[0] / kDeg,
                             g.angles[1] / kDeg, g.angles[2] / kDeg});
      std::vector<double> row{t};
      for (int i = 0; i < m; ++i) row.push_back(d.length[i] / kMm);
      for (int i = 0; i < m; ++i) row.push_back(v[i] / kMm);
      for (int i = 0; i < m; ++i) row.push_back(tr.feasible() ? tr.tensions[i] : std::nan(""));
      row.push_back(tr.margin);
      cables.rows.push_back(std::move(row));
      vmax = vmax.cwiseMax(v.cwiseAbs());
      if (tr.feasible()) {
        tmax = std::max(tmax, tr.tensions.maxCoeff()), tmin = std::min(tmin, tr.tensions.minCoeff());
      } else {
        ++infeasible;
      }
      margin = std::min(margin, tr.margin);
    }
    AnalysisOutput out;
    for (int i = 0; i < m; ++i) out.values.emplace_back(Cable("peak_speed_cable", i, "mm_s"), vmax[i] / kMm);
    out.values.emplace_back("peak_speed_mm_s", vmax.maxCoeff() / kMm);
    const bool none = infeasible == samples_ + 1;  // no step had feasible tensions
    out.values.emplace_back("peak_tension_N", none ? NAN : tmax);
    out.values.emplace_back("lowest_tension_N", none ? NAN : tmin);
    out.values.emplace_back("tension_margin_N", margin);
    out.values.emplace_back("infeasible_steps", infeasible);
    out.tables.push_back(std::move(pelvis));
    out.tables.push_back(std::move(cables));
    return out;
  }

 private:
  SpatialShape shape_;
  SpatialGait gait_;
  PlatformBody body_;
  int samples_;
};

// The robot drawn at chosen poses: the frame (the anchors' bounding box), the cables, the
// platform's body (the attachments' hull) and the obstacles, with what interferes.
class Layout final : public Analysis {
 public:
  Layout(const Settings& s, const ProblemSpec& problem)
      : shape_(SpatialShapeOf(problem)), interference_(SpatialInterferenceModelFrom(s)),
        min_clearance_(s.at("min_clearance")[0]) {
    const char* names[6] = {"pose_x", "pose_y", "pose_z", "pose_roll", "pose_pitch", "pose_yaw"};
    for (int k = 0; k < 6; ++k) pose_[k] = s.at(names[k]);
    for (int k = 1; k < 6; ++k) {
      if (pose_[k].size() != pose_[0].size()) {
        throw SettingError(names[k], std::string("pose_x ... pose_yaw give one value per pose: pose_x has ") +
                                         std::to_string(pose_[0].size()) + ", " + names[k] + " " +
                                         std::to_string(pose_[k].size()));
      }
    }
    if (pose_[0].size() > kMaxPoses) throw SettingError("pose_x", "at most " + std::to_string(kMaxPoses) + " poses");
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const SpatialCableRobot robot = SpatialRobotFrom(shape_, p);
    const SpatialInterferenceChecker checker(robot, interference_);
    const std::vector<std::pair<int, int>> body = checker.BodyEdges();
    const Eigen::Vector3d lo = robot.anchors.rowwise().minCoeff(), hi = robot.anchors.rowwise().maxCoeff();
    SpatialCableData d(robot);
    AnalysisOutput out;
    AnalysisTable table{"layout",
                        {"pose", "part", "item", "x0_mm", "y0_mm", "z0_mm", "x1_mm", "y1_mm", "z1_mm", "radius_mm",
                         "interfering"},
                        {}};
    for (std::size_t k = 0; k < pose_[0].size(); ++k) {
      const Eigen::Vector3d position(pose_[0][k], pose_[1][k], pose_[2][k]);
      const Eigen::Matrix3d rotation = RollPitchYaw(pose_[3][k], pose_[4][k], pose_[5][k]);
      const double pose_number = static_cast<double>(k + 1);
      auto add = [&](double part, std::size_t item, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                     bool interfering) {
        table.rows.push_back({pose_number, part, static_cast<double>(item + 1), a.x() / kMm, a.y() / kMm, a.z() / kMm,
                              b.x() / kMm, b.y() / kMm, b.z() / kMm, radius / kMm, interfering ? 1.0 : 0.0});
      };
      // The bounding box's 12 edges: between corners that differ in one coordinate.
      std::size_t edge = 0;
      for (int c = 0; c < 8; ++c) {
        for (int axis = 0; axis < 3; ++axis) {
          if (c >> axis & 1) continue;
          auto corner = [&](int bits) {
            return Eigen::Vector3d(bits & 1 ? hi.x() : lo.x(), bits & 2 ? hi.y() : lo.y(), bits & 4 ? hi.z() : lo.z());
          };
          add(drawing::kFrame, edge++, corner(c), corner(c | 1 << axis), 0, false);
        }
      }
      if (!InverseKinematics(robot, d, position, rotation)) {
        throw std::invalid_argument("pose " + std::to_string(k + 1) + ": a cable of zero length");
      }
      InterferingParts parts;
      const SpatialInterference f = checker.At(position, rotation, min_clearance_, &parts);
      const Eigen::Matrix3Xd attached = (rotation * robot.attachments).colwise() + position;
      int interfering = 0;
      for (int i = 0; i < robot.num_cables(); ++i) {
        add(drawing::kCable, static_cast<std::size_t>(i), attached.col(i), robot.anchors.col(i), 0.5 * interference_.cable_diameter,
            parts.cables[i] != 0);
        interfering += parts.cables[i] != 0;
      }
      for (std::size_t e = 0; e < body.size(); ++e) {
        add(drawing::kPlatform, e, attached.col(body[e].first), attached.col(body[e].second), 0, parts.platform);
      }
      for (std::size_t o = 0; o < interference_.obstacles.size(); ++o) {
        const SpatialObstacle& ob = interference_.obstacles[o];
        if (ob.points.size() <= 2) {
          add(drawing::kObstacle, o, ob.points.front(), ob.points.back(), ob.radius, parts.obstacles[o] != 0);
          continue;
        }
        const ConvexSolid solid(ob.points);  // a solid: its hull's edges
        for (const auto& [i, j] : solid.edges) {
          add(drawing::kObstacle, o, solid.points.col(i), solid.points.col(j), ob.radius, parts.obstacles[o] != 0);
        }
      }
      AddPoseInterference(out, "pose_" + std::to_string(k + 1) + "_", interfering, f.clearance, f.penetration);
    }
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  static constexpr std::size_t kMaxPoses = 16;
  SpatialShape shape_;
  std::vector<double> pose_[6];  // x, y, z, roll, pitch, yaw of each pose
  SpatialInterferenceModel interference_;
  double min_clearance_;
};

}  // namespace

AnalysisSpec SpatialLayoutAnalysisSpec() {
  return {"cable_robot.spatial_layout",
          "the robot drawn at chosen poses: frame (the anchors' bounding box), cables, the platform's body (the "
          "attachments' convex hull) and obstacles, with the cables and parts that interfere",
          SpatialProblemKinds(),
          JoinSettings({ListSetting("pose_x", Quantity::kLength, {0.0}, "each pose's x (one value per pose, at most 16)"),
                        ListSetting("pose_y", Quantity::kLength, {0.0}, "each pose's y"),
                        ListSetting("pose_z", Quantity::kLength, {0.0}, "each pose's z"),
                        ListSetting("pose_roll", Quantity::kAngle, {0.0}, "each pose's roll"),
                        ListSetting("pose_pitch", Quantity::kAngle, {0.0}, "each pose's pitch"),
                        ListSetting("pose_yaw", Quantity::kAngle, {0.0}, "each pose's yaw")},
                       SpatialInterferenceSettings()),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Layout>(s, p); }};
}

AnalysisSpec SpatialWorkspaceAnalysisSpec() {
  return {"cable_robot.spatial_workspace",
          "Monte-Carlo constant-orientation and total-orientation workspaces over a box of positions, with volumes: "
          "wrench-feasible, interference-free and both",
          SpatialProblemKinds(),
          JoinSettings(
              JoinSettings(
                  Requirements({Formerly("total_roll", IntervalSetting("region_roll", Quantity::kAngle, -5 * kDeg, 5 * kDeg,
                                                                       "required roll: the total-orientation workspace's")),
                                Formerly("total_pitch", IntervalSetting("region_pitch", Quantity::kAngle, -5 * kDeg,
                                                                        5 * kDeg, "required pitch")),
                                Formerly("total_yaw", IntervalSetting("region_yaw", Quantity::kAngle, -5 * kDeg, 5 * kDeg,
                                                                      "required yaw"))}),
                  {Formerly("region_x", IntervalSetting("sample_x", Quantity::kLength, 0, 0,
                                                        "positions sampled in x; [0, 0]: the anchors' extent (their "
                                                        "bounding box)")),
                   Formerly("region_y", IntervalSetting("sample_y", Quantity::kLength, 0, 0,
                                                        "positions sampled in y; [0, 0]: the anchors' extent")),
                   Formerly("region_z", IntervalSetting("sample_z", Quantity::kLength, 0, 0,
                                                        "positions sampled in z; [0, 0]: the anchors' extent")),
                   NumbersSetting("orientation", Quantity::kAngle, {0.0, 0.0, 0.0},
                                  "roll, pitch, yaw of the constant-orientation workspace"),
               CountSetting("orientation_steps", 3, 1,
                            "grid steps per angle across the ranges (corners included from 2; 1: the middle)", 21),
               CountSetting("samples", 20000, 1, "positions sampled over the region, each a row",
                            kMaxTableRows / 4),
               SeedSetting("seed of the samples")}),
              JoinSettings(SpatialLoadSettings(), SpatialInterferenceSettings())),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Workspace>(s, p); }};
}

AnalysisSpec SpatialGaitAnalysisSpec() {
  return {"cable_robot.spatial_gait",
          "cable lengths, speeds and tensions along a 3-D gait-scale pelvis motion (Eq. 12 extended; an assumption)",
          SpatialProblemKinds(),
          JoinSettings(SpatialGaitSettings(""),
                       {CountSetting("samples", 200, 2, "time steps over one stride, each a row", kMaxTableRows)}),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Gait>(s, p); }};
}

}  // namespace rehabopt::cable_robot

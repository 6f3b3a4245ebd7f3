#include "evaluators/cable_robot/cable_analyses.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "evaluators/boundary_contour.hpp"
#include "evaluators/cable_robot/cable_evaluators.hpp"
#include "evaluators/cable_robot/interference_shared.hpp"
#include "evaluators/cable_robot/workspace_tests.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/paper_test_region.hpp"
#include "problems/cable_robot/tension.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;

std::string Cable(const char* what, int i, const char* unit) {
  return std::string(what) + std::to_string(i + 1) + "_" + unit;
}

std::string DegName(double theta) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", theta / kDeg);
  std::string s = buf;
  for (char& c : s) c = c == '-' ? 'm' : (c == '.' ? 'p' : c);
  return s;
}

class Gait final : public Analysis {
 public:
  Gait(const Settings& s, const ProblemSpec& problem)
      : layout_(PlanarLayoutOf(problem)), mass_(s.at("mass")[0]), inertia_(s.at("inertia")[0]), samples_(static_cast<int>(WholeValue(s, "samples"))) {}

  AnalysisOutput Run(std::span<const double> p) const override {
    const CableRobotModel m = layout_.RobotFrom(p);
    const int n = m.num_cables();
    CableRobotData d(m);
    AnalysisTable table{"gait", {"t_s", "x_mm", "y_mm", "theta_deg"}, {}};
    for (const char* what : {"l", "v", "a", "T"}) {
      for (int i = 0; i < n; ++i) {
        table.columns.push_back(Cable(what, i, *what == 'l' ? "mm" : *what == 'v' ? "mm_s" : *what == 'a' ? "mm_s2" : "N"));
      }
    }
    table.columns.push_back("margin_N");
    Eigen::VectorXd v(n), a(n), vmax = Eigen::VectorXd::Zero(n), amax = Eigen::VectorXd::Zero(n);
    double tmax = 0, tmin = INFINITY, margin = INFINITY;
    for (int k = 0; k <= samples_; ++k) {
      const double t = kPaperGaitPeriod * k / samples_;
      const GaitState g = PaperGait(t);
      if (!PlacePlatform(m, d, g.pose)) {
        throw std::invalid_argument("the platform leaves the frame along the gait at t = " + std::to_string(t) + " s");
      }
      CableRates(d, g.twist, g.acceleration, v, a);
      const Eigen::Vector3d wrench(mass_ * g.acceleration.x(), mass_ * g.acceleration.y(), inertia_ * g.acceleration.z());
      const TensionResult tr = DistributeTensions(m, d, wrench);
      std::vector<double> row{t, g.pose.x() / kMm, g.pose.y() / kMm, g.pose.z() / kDeg};
      for (int i = 0; i < n; ++i) row.push_back(d.length[i] / kMm);
      for (int i = 0; i < n; ++i) row.push_back(v[i] / kMm);
      for (int i = 0; i < n; ++i) row.push_back(a[i] / kMm);
      for (int i = 0; i < n; ++i) row.push_back(tr.tensions.size() ? tr.tensions[i] : std::nan(""));
      row.push_back(tr.margin);
      table.rows.push_back(row);
      vmax = vmax.cwiseMax(v.cwiseAbs());
      amax = amax.cwiseMax(a.cwiseAbs());
      if (tr.tensions.size()) tmax = std::max(tmax, tr.tensions.maxCoeff()), tmin = std::min(tmin, tr.tensions.minCoeff());
      margin = std::min(margin, tr.margin);
    }
    AnalysisOutput out;
    for (int i = 0; i < n; ++i) out.values.emplace_back(Cable("peak_speed_cable", i, "mm_s"), vmax[i] / kMm);
    for (int i = 0; i < n; ++i) out.values.emplace_back(Cable("peak_acceleration_cable", i, "mm_s2"), amax[i] / kMm);
    out.values.emplace_back("peak_speed_mm_s", vmax.maxCoeff() / kMm);
    out.values.emplace_back("peak_acceleration_mm_s2", amax.maxCoeff() / kMm);
    out.values.emplace_back("peak_tension_N", tmax);
    out.values.emplace_back("lowest_tension_N", tmin);
    out.values.emplace_back("tension_margin_N", margin);
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  PlanarLayout layout_;
  double mass_, inertia_;
  int samples_;
};

class Workspace final : public Analysis {
 public:
  Workspace(const Settings& s, const ProblemSpec& problem)
      : layout_(PlanarLayoutOf(problem)), slices_(s.at("slices")),
        total_(s.at("region_theta")),
        steps_(static_cast<int>(WholeValue(s, "theta_steps"))),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        corners_(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        region_x_(s.at("region_x")),
        region_y_(s.at("region_y")),
        paper_(PaperOutputs(s, problem)),
        interference_(InterferenceModelFrom(s, layout_)),
        min_clearance_(s.at("min_clearance")[0]) {
    // Every workspace (each slice and the total one) tabulates its samples.
    if (static_cast<double>(slices_.size() + 1) * static_cast<double>(samples_) > kMaxTableRows) {
      throw SettingError("samples", "samples x (slices + 1) must be at most " + std::to_string(long(kMaxTableRows)) +
                                        " rows, got " + std::to_string(samples_) + " x " +
                                        std::to_string(slices_.size() + 1));
    }
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const CableRobotModel m = layout_.RobotFrom(p);
    AnalysisOutput out;
    for (std::size_t k = 0; k < slices_.size(); ++k) {
      Sample(m, "slice_" + DegName(slices_[k]) + "deg", {slices_[k]}, seed_ + k, out);
    }
    Sample(m, "total_" + DegName(total_[0]) + "_" + DegName(total_[1]) + "deg",
           Linspace(total_[0], total_[1], steps_), seed_ + slices_.size(), out);
    // What the plots draw around the workspaces: the frame and the required region.
    AnalysisTable frame{"frame", {"x_mm", "y_mm"}, {}};
    for (Eigen::Index k = 0; k < m.hull.cols(); ++k) frame.rows.push_back({m.hull(0, k) / kMm, m.hull(1, k) / kMm});
    out.tables.push_back(std::move(frame));
    out.tables.push_back({"required_region",
                          {"x_mm", "y_mm"},
                          {{region_x_[0] / kMm, region_y_[0] / kMm},
                           {region_x_[1] / kMm, region_y_[0] / kMm},
                           {region_x_[1] / kMm, region_y_[1] / kMm},
                           {region_x_[0] / kMm, region_y_[1] / kMm}}});
    return out;
  }

 private:
  // The workspaces a point can be in: the paper's test and wrench closure and feasibility
  // (ClassifyPoint's events), interference-free at every orientation, and both of the last.
  enum : unsigned { kFree = 16u, kFreeAndFeasible = 32u };
  struct Kind {
    unsigned event;
    const char* column;  // in the samples' table, and the area's name
    bool paper;          // the paper's test, or how the others differ from it
  };
  static constexpr Kind kKinds[] = {{kPaperTest, "paper", true},        {kWrenchClosure, "closure", false},
                                    {kWrenchFeasible, "feasible", false}, {kFree, "free", false},
                                    {kFreeAndFeasible, "free_feasible", false}};

  // kFree and kFreeAndFeasible added to ClassifyPoint's events of a point.
  static unsigned WithInterference(const CableRobotModel& m, CableRobotData& d, const InterferenceChecker& checker,
                                   double clearance, double x, double y, const std::vector<double>& thetas, unsigned events) {
    for (const double theta : thetas) {
      const Eigen::Vector3d pose(x, y, theta);
      if (!PlacePlatform(m, d, pose)) return events;
      const Interference f = checker.At(d, pose, clearance);
      if (f.cables || f.cable_platform || f.obstacle) return events;
    }
    return events | kFree | (events & kWrenchFeasible ? kFreeAndFeasible : 0u);
  }

  // One workspace: samples over the frame's bounding box, every orientation of `thetas`.
  void Sample(const CableRobotModel& m, const std::string& name, const std::vector<double>& thetas, std::uint64_t seed,
              AnalysisOutput& out) const {
    const Eigen::Vector2d lo = m.hull.rowwise().minCoeff(), hi = m.hull.rowwise().maxCoeff();
    std::vector<std::array<double, 2>> xy(samples_);
    std::vector<unsigned> events(samples_);
    const WorkspaceSampler sampler(m);
    const InterferenceChecker checker(m, interference_);
    ForEachRange(samples_, seed, WorkspaceSampler::kClassifyDraws, [&](long long first, long long last, CounterRng& rng) {
      sampler.ClassifyBlock(rng, last - first, lo, hi, thetas, corners_, events.data() + first, xy.data() + first, true);
      CableRobotData d(m);
      for (long long i = first; i < last; ++i) {
        events[i] = WithInterference(m, d, checker, min_clearance_, xy[i][0], xy[i][1], thetas, events[i]);
      }
    });
    std::vector<Kind> kinds;
    for (const Kind& k : kKinds) {
      if (paper_ || !k.paper) kinds.push_back(k);
    }
    AnalysisTable table{name, {"x_mm", "y_mm"}, {}};
    unsigned drawn = 0;
    for (const Kind& k : kinds) table.columns.push_back(k.column), drawn |= k.event;
    std::vector<long long> hits(kinds.size());
    std::array<long long, 3> paper_hits{};  // disagreement, then each way round
    for (long long i = 0; i < samples_; ++i) {
      for (std::size_t k = 0; k < kinds.size(); ++k) hits[k] += (events[i] & kinds[k].event) != 0;
      paper_hits[0] += (events[i] & kTestsDisagree) != 0;
      paper_hits[1] += (events[i] & kPaperTest) && !(events[i] & kWrenchClosure);
      paper_hits[2] += (events[i] & kWrenchClosure) && !(events[i] & kPaperTest);
      if (events[i] & drawn) {
        std::vector<double> row{xy[i][0] / kMm, xy[i][1] / kMm};
        for (const Kind& k : kinds) row.push_back(events[i] & k.event ? 1 : 0);
        table.rows.push_back(std::move(row));
      }
    }
    const double box = (hi - lo).prod();
    auto area = [&](const std::string& label, long long n) {
      const double f = static_cast<double>(n) / samples_;
      out.values.emplace_back(name + "_" + label + "_area_m2", box * f);
      out.values.emplace_back(name + "_" + label + "_area_se_m2", box * std::sqrt(f * (1 - f) / samples_));
    };
    for (std::size_t k = 0; k < kinds.size(); ++k) area(kinds[k].column, hits[k]);
    if (paper_) {
      area("disagreement", paper_hits[0]);
      area("paper_without_closure", paper_hits[1]);
      area("closure_without_paper", paper_hits[2]);
    }
    // The paper's test region is a convex polygon (problems/cable_robot/paper_test_region.hpp):
    // its extents and area exactly, not from the samples.
    const ConvexPolygon region = paper_ ? PaperTestRegion(m, thetas) : ConvexPolygon{};
    if (paper_) out.values.emplace_back(name + "_paper_exact_area_m2", region.Area());
    if (!region.vertices.empty()) {
      out.values.emplace_back(name + "_paper_x_extent_mm", (region.Upper().x() - region.Lower().x()) / kMm);
      out.values.emplace_back(name + "_paper_y_extent_mm", (region.Upper().y() - region.Lower().y()) / kMm);
    }
    out.tables.push_back(std::move(table));
    // The boundaries for the plots, numbered as kKinds from 1: the paper's region exactly, the
    // others as the contour of their tests on a grid over the frame (each crossing bisected
    // along its cell edge).
    AnalysisTable boundaries{name + "_boundaries", {"workspace", "x0_mm", "y0_mm", "x1_mm", "y1_mm"}, {}};
    auto add = [&](double workspace, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      boundaries.rows.push_back({workspace, a.x() / kMm, a.y() / kMm, b.x() / kMm, b.y() / kMm});
    };
    for (std::size_t k = 0; k < region.vertices.size(); ++k) {
      add(1, region.vertices[k], region.vertices[(k + 1) % region.vertices.size()]);
    }
    CableRobotData d(m);
    for (std::size_t k = 1; k < std::size(kKinds); ++k) {
      const unsigned bit = kKinds[k].event;
      for (const Segment& s : BoundaryContour(lo, hi, kContourNodes, [&](const Eigen::Vector2d& q) {
             const unsigned e = ClassifyPoint(m, d, q.x(), q.y(), thetas, corners_);
             return ((bit & (kFree | kFreeAndFeasible) ? WithInterference(m, d, checker, min_clearance_, q.x(), q.y(), thetas, e)
                                                        : e) &
                     bit) != 0;
           })) {
        add(static_cast<double>(k + 1), s.a, s.b);
      }
    }
    out.tables.push_back(std::move(boundaries));
  }

  PlanarLayout layout_;
  std::vector<double> slices_, total_;
  int steps_;
  long long samples_;
  std::uint64_t seed_;
  std::vector<Eigen::Vector3d> corners_;
  std::vector<double> region_x_, region_y_;
  bool paper_;
  InterferenceModel interference_;
  double min_clearance_;
  static constexpr int kContourNodes = 81;  // per axis of the frame's box
};

class OrientationRange final : public Analysis {
 public:
  OrientationRange(const Settings& s, const ProblemSpec& problem)
      : layout_(PlanarLayoutOf(problem)), nodes_(static_cast<int>(WholeValue(s, "nodes"))), step_(s.at("theta_step")[0]), limit_(s.at("theta_limit")[0]) {
    if (!(limit_ >= step_)) throw SettingError("theta_limit", "theta_limit must be >= theta_step");
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const CableRobotModel m = layout_.RobotFrom(p);
    CableRobotData d(m);
    const Eigen::Vector2d lo = m.hull.rowwise().minCoeff(), hi = m.hull.rowwise().maxCoeff();
    AnalysisTable table{"orientation_range",
                        {"x_mm", "y_mm", "paper_min_deg", "paper_max_deg", "closure_min_deg", "closure_max_deg"},
                        {}};
    AnalysisOutput out;
    for (int i = 0; i < nodes_; ++i) {
      if (InterruptRequested()) throw EvaluationInterrupted{};  // a stop within a column of nodes
      for (int j = 0; j < nodes_; ++j) {
        // Node centres of an nodes x nodes grid over the frame, so the centre (0, 0) is a node for odd counts.
        const double x = lo.x() + (hi.x() - lo.x()) * (i + 0.5) / nodes_;
        const double y = lo.y() + (hi.y() - lo.y()) * (j + 0.5) / nodes_;
        const auto paper = Range(m, d, x, y, [&] { return PaperControllable(m, d); });
        const auto closure = Range(m, d, x, y, [&] { return WrenchClosure(m, d); });
        if (std::isnan(paper[0]) && std::isnan(closure[0])) continue;
        table.rows.push_back({x / kMm, y / kMm, paper[0] / kDeg, paper[1] / kDeg, closure[0] / kDeg, closure[1] / kDeg});
        if (i == nodes_ / 2 && j == nodes_ / 2 && nodes_ % 2 == 1) {
          out.values.emplace_back("centre_paper_max_deg", paper[1] / kDeg);
          out.values.emplace_back("centre_paper_min_deg", paper[0] / kDeg);
          out.values.emplace_back("centre_closure_max_deg", closure[1] / kDeg);
          out.values.emplace_back("centre_closure_min_deg", closure[0] / kDeg);
        }
      }
    }
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  // [min, max] orientation reachable from 0 in steps while `test` holds; NaN when theta = 0 fails.
  template <typename Test>
  std::array<double, 2> Range(const CableRobotModel& m, CableRobotData& d, double x, double y, Test test) const {
    auto ok = [&](double t) { return PlacePlatform(m, d, {x, y, t}) && test(); };
    if (!ok(0.0)) return {std::nan(""), std::nan("")};
    std::array<double, 2> r{0.0, 0.0};
    while (r[1] + step_ <= limit_ + 1e-12 && ok(r[1] + step_)) r[1] += step_;
    while (r[0] - step_ >= -limit_ - 1e-12 && ok(r[0] - step_)) r[0] -= step_;
    return r;
  }

  PlanarLayout layout_;
  int nodes_;
  double step_, limit_;
};

// The robot drawn: the frame, the cables, the platform's body and the obstacles at chosen
// poses, with what interferes flagged (the interference model of cable_interference).
class Layout final : public Analysis {
 public:
  Layout(const Settings& s, const ProblemSpec& problem)
      : layout_(PlanarLayoutOf(problem)),
        x_(s.at("pose_x")),
        y_(s.at("pose_y")),
        theta_(s.at("pose_theta")),
        interference_(InterferenceModelFrom(s, layout_)),
        min_clearance_(s.at("min_clearance")[0]) {
    if (y_.size() != x_.size() || theta_.size() != x_.size()) {
      throw SettingError(y_.size() != x_.size() ? "pose_y" : "pose_theta",
                         "pose_x, pose_y and pose_theta give one value per pose: " + std::to_string(x_.size()) + ", " +
                             std::to_string(y_.size()) + " and " + std::to_string(theta_.size()) + " values");
    }
    if (x_.size() > kMaxPoses) throw SettingError("pose_x", "at most " + std::to_string(kMaxPoses) + " poses");
  }

  AnalysisOutput Run(std::span<const double> p) const override {
    const CableRobotModel m = layout_.RobotFrom(p);
    const InterferenceChecker checker(m, interference_);
    const Eigen::Matrix2Xd body = ConvexHull(m.attachments);
    CableRobotData d(m);
    AnalysisOutput out;
    AnalysisTable table{"layout", {"pose", "part", "item", "x0_mm", "y0_mm", "x1_mm", "y1_mm", "radius_mm", "interfering"}, {}};
    for (std::size_t k = 0; k < x_.size(); ++k) {
      const Eigen::Vector3d pose(x_[k], y_[k], theta_[k]);
      const std::string name = "pose_" + std::to_string(k + 1) + "_";
      const double pose_number = static_cast<double>(k + 1);
      auto add = [&](double part, Eigen::Index item, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius,
                     bool interfering) {
        table.rows.push_back({pose_number, part, static_cast<double>(item + 1), a.x() / kMm, a.y() / kMm, b.x() / kMm,
                              b.y() / kMm, radius / kMm, interfering ? 1.0 : 0.0});
      };
      for (Eigen::Index e = 0; e < m.hull.cols(); ++e) {
        add(drawing::kFrame, e, m.hull.col(e), m.hull.col((e + 1) % m.hull.cols()), 0, false);
      }
      if (!InverseKinematics(m, d, pose)) {
        throw std::invalid_argument("pose " + std::to_string(k + 1) + ": a cable of zero length");
      }
      InterferingParts parts;
      const Interference f = checker.At(d, pose, min_clearance_, &parts);
      int interfering = 0;
      for (int i = 0; i < m.num_cables(); ++i) {
        add(drawing::kCable, i, d.p.col(i), m.anchors.col(i), 0.5 * interference_.cable_diameter, parts.cables[i] != 0);
        interfering += parts.cables[i] != 0;
      }
      const Eigen::Rotation2Dd turn(pose.z());
      for (Eigen::Index e = 0; e < body.cols(); ++e) {
        const Eigen::Vector2d a = turn * Eigen::Vector2d(body.col(e)) + pose.head<2>();
        const Eigen::Vector2d b = turn * Eigen::Vector2d(body.col((e + 1) % body.cols())) + pose.head<2>();
        add(drawing::kPlatform, e, a, b, 0, parts.platform);
      }
      for (std::size_t o = 0; o < interference_.obstacles.size(); ++o) {
        const Obstacle& ob = interference_.obstacles[o];
        const std::size_t n = ob.points.size();
        for (std::size_t e = 0; e < (n < 3 ? 1 : n); ++e) {
          add(drawing::kObstacle, static_cast<Eigen::Index>(o), ob.points[e], ob.points[n == 2 ? 1 : (e + 1) % n], ob.radius,
              parts.obstacles[o] != 0);
        }
      }
      out.values.emplace_back(name + "inside_frame", InsideFrame(m, d) ? 1.0 : 0.0);
      AddPoseInterference(out, name, interfering, f.clearance, f.penetration);
    }
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  static constexpr std::size_t kMaxPoses = 16;
  PlanarLayout layout_;
  std::vector<double> x_, y_, theta_;
  InterferenceModel interference_;
  double min_clearance_;
};

}  // namespace

AnalysisSpec GaitAnalysisSpec() {
  return {"cable_robot.gait",
          "cable lengths, speeds, accelerations and tensions along the gait of Eq. 12 (Fig. 6)",
          PlanarProblemKinds(),
          JoinSettings(
              Requirements(
                  {NumberSetting("mass", Quantity::kMass, 15.0, "effective pelvis mass (assumption)", 0),
                   NumberSetting("inertia", Quantity::kInertia, 0.5, "pelvis moment of inertia about the vertical (assumption)", 0)}),
              {CountSetting("samples", 400, 2, "time steps over one period (2 s), each a row", kMaxTableRows)}),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Gait>(s, p); }};
}

AnalysisSpec WorkspaceAnalysisSpec() {
  return {"cable_robot.workspace",
          "Monte-Carlo workspace slices and the total-orientation workspace (Fig. 5 for the paper's robot): wrench "
          "closure, wrench feasibility, interference-free and both",
          PlanarProblemKinds(),
          JoinSettings(
              JoinSettings(
                  Requirements(
                      {Formerly("total_theta", IntervalSetting("region_theta", Quantity::kAngle, -5 * kDeg, 5 * kDeg,
                                                               "required orientations: the total-orientation workspace's")),
                       NumbersSetting("load", Quantity::kForce, {20.0, 20.0},
                                      "load box +-Fx, +-Fy for the wrench-feasible workspace", 0),
                       NumberSetting("load_moment", Quantity::kTorque, 2.0, "load moment +-Mz", 0),
                       IntervalSetting("region_x", Quantity::kLength, -12.5 * kMm, 12.5 * kMm,
                                       "required region in x, drawn on the plots (the paper's ~25 mm square)"),
                       IntervalSetting("region_y", Quantity::kLength, -12.5 * kMm, 12.5 * kMm, "required region in y, drawn")}),
                  {ListSetting("slices", Quantity::kAngle, {0.0, 5 * kDeg, 15 * kDeg}, "constant orientations"),
           CountSetting("theta_steps", 11, 1, "orientations checked across region_theta", 1000),
           CountSetting("samples", 20000, 1, "samples per workspace (the paper's 20,000), each a row; x (slices + 1) at "
                                             "most 10^6", kMaxTableRows),
           SeedSetting("seed of the samples"),
           PaperOutputsSetting()}),
              InterferenceSettings()),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Workspace>(s, p); }};
}

AnalysisSpec LayoutAnalysisSpec() {
  return {"cable_robot.layout",
          "the robot drawn at chosen poses: frame, cables, the platform's body (the attachments' convex hull) and "
          "obstacles, with the cables and parts that interfere",
          PlanarProblemKinds(),
          JoinSettings({ListSetting("pose_x", Quantity::kLength, {0.0}, "each pose's x (one value per pose, at most 16)"),
                        ListSetting("pose_y", Quantity::kLength, {0.0}, "each pose's y"),
                        ListSetting("pose_theta", Quantity::kAngle, {0.0}, "each pose's orientation")},
                       InterferenceSettings()),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Layout>(s, p); }};
}

AnalysisSpec OrientationRangeAnalysisSpec() {
  return {"cable_robot.orientation_range",
          "largest and smallest orientation at each point of a grid over the frame (Fig. 4)",
          PlanarProblemKinds(),
          {CountSetting("nodes", 41, 2, "grid nodes per axis (nodes^2 points, each a row)", 1000),
           NumberSetting("theta_step", Quantity::kAngle, 0.5 * kDeg, "orientation step of the scan", 0.01 * kDeg),
           NumberSetting("theta_limit", Quantity::kAngle, 45 * kDeg, "largest |orientation| scanned (>= theta_step)",
                         0.01 * kDeg, 180 * kDeg)},
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<OrientationRange>(s, p); }};
}

}  // namespace rehabopt::cable_robot

#include "rfppo/ompl_baseline.hpp"

#include <chrono>
#include <stdexcept>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>

#include "rfppo/md_rrt_star.hpp"
#include "validate.hpp"

namespace ob = ompl::base;

namespace rfppo {

namespace {

Eigen::Vector3d point(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1], v->values[2]};
}

/// Straight-line edges checked with the same exact terrain clearance as MD-RRT*'s steps.
class ClearanceMotionValidator : public ob::MotionValidator {
 public:
  ClearanceMotionValidator(const ob::SpaceInformationPtr& si, std::shared_ptr<const Terrain> t, double m)
      : ob::MotionValidator(si), terrain_(std::move(t)), min_clearance_(m) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const Eigen::Vector3d p = point(a), q = point(b);
    if (!terrain_->contains(q.x(), q.y())) {
      invalid_++;
      return false;
    }
    const bool ok = terrain_->clears(p, q, min_clearance_);
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last) const override {
    const bool ok = checkMotion(a, b);
    if (!ok) {
      si_->copyState(last.first, a);
      last.second = 0.0;
    }
    return ok;
  }

 private:
  std::shared_ptr<const Terrain> terrain_;
  double min_clearance_;
};

}  // namespace

OmplBaselinePlan planOmplInformedRrtStar(std::shared_ptr<const Terrain> terrain, const Eigen::Vector3d& start,
                                         const Eigen::Vector3d& goal, double min_clearance, double goal_radius,
                                         double range, double time_limit) {
  detail::requireFinite(start, "baseline start");
  detail::requireFinite(goal, "baseline goal");
  detail::requireNonNegative(min_clearance, "baseline min clearance");
  detail::requirePositive(goal_radius, "baseline goal radius");
  detail::requirePositive(range, "baseline range");
  detail::requirePositive(time_limit, "baseline time limit");
  auto si = MdRrtStar::makeSpaceInformation(terrain, min_clearance);
  si->setMotionValidator(std::make_shared<ClearanceMotionValidator>(si, terrain, min_clearance));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<ob::RealVectorStateSpace> s(si->getStateSpace()), g(si->getStateSpace());
  for (int i = 0; i < 3; ++i) s[i] = start[i], g[i] = goal[i];
  pdef->addStartState(s);
  auto gs = std::make_shared<ob::GoalState>(si);
  gs->setState(g);
  gs->setThreshold(goal_radius);
  pdef->setGoal(gs);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
  OmplBaselinePlan out;
  const auto t0 = std::chrono::steady_clock::now();
  pdef->setIntermediateSolutionCallback([&](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost&) {
    if (!out.first_solution_time_s)
      out.first_solution_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  auto planner = std::make_shared<ompl::geometric::InformedRRTstar>(si);
  planner->setRange(range);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(time_limit));
  out.found = status == ob::PlannerStatus::EXACT_SOLUTION;
  if (pdef->hasSolution()) {
    auto path = pdef->getSolutionPath()->as<ompl::geometric::PathGeometric>();
    for (std::size_t k = 0; k < path->getStateCount(); ++k) out.positions.push_back(point(path->getState(k)));
  }
  return out;
}

}  // namespace rfppo

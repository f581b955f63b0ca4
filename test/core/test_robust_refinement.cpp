#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/robust_refinement.h>
#include <pcl_dgr/core/weighted_procrustes.h>

using namespace pcl_dgr::core;

namespace {
RigidTransform perturb(const RigidTransform& T, double angle_deg, double shift)
{
  RigidTransform out = T;
  out.rotation = pcl_dgr_test::rotationAbout(Eigen::Vector3d(1, 2, 3), angle_deg * M_PI / 180.0) * T.rotation;
  out.translation += Eigen::Vector3d(shift, -shift, 0.5 * shift);
  return out;
}
} // namespace

TEST_CASE("robust loss follows the reference's discontinuous smooth-L1", "[refinement]")
{
  // One correspondence with residual d (in units of q): loss d^2/2 inside, (sqrt(d^2+eps)-0.5)/2 outside.
  Eigen::Matrix3Xd src = Eigen::Matrix3Xd::Zero(3, 1), tgt(3, 1);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(1);
  const double q = 0.1;
  tgt << 0.5 * q, 0, 0;
  CHECK(robustRegistrationLoss(src, tgt, w, RigidTransform{}, q) == Approx(0.125));
  tgt << 2.0 * q, 0, 0;
  CHECK(robustRegistrationLoss(src, tgt, w, RigidTransform{}, q) == Approx(0.75).epsilon(1e-6));
  tgt << 0.999 * q, 0, 0; // just inside: about 0.5; just outside: about 0.25
  const double inside = robustRegistrationLoss(src, tgt, w, RigidTransform{}, q);
  tgt << 1.001 * q, 0, 0;
  const double outside = robustRegistrationLoss(src, tgt, w, RigidTransform{}, q);
  CHECK(inside == Approx(0.499).epsilon(1e-3));
  CHECK(outside == Approx(0.25).epsilon(1e-2));
}

TEST_CASE("robust refinement converges from a perturbed pose despite outliers", "[refinement]")
{
  CounterRng rng(31, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(3000, truth, 0.01, 0.4, 17, 3.0);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(3000); // outliers carry full weight too
  const RigidTransform start = perturb(truth, 3.0, 0.05);
  for (const RefinementSolver solver : {RefinementSolver::Adam, RefinementSolver::Irls}) {
    RefinementOptions options;
    options.solver = solver;
    options.quantization_size = 0.1;
    const RefinementResult r = refineRigidTransform(p.source, p.target, w, start, options);
    INFO("solver " << toString(solver) << " iterations " << r.iterations);
    REQUIRE(r.ok);
    CHECK(r.final_loss < r.initial_loss);
    CHECK(r.iterations <= (solver == RefinementSolver::Adam ? 1000 : options.irls_max_iterations));
    CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 0.5);
    CHECK(translationError(r.transform.translation, truth.translation) < 0.02);
  }
  // Plain least squares on the same data is pulled off by the outliers: the robust loss matters.
  const ProcrustesResult ls = weightedProcrustes(p.source, p.target, w);
  CHECK(translationError(ls.transform.translation, truth.translation) > 0.02);
}

TEST_CASE("robust refinement rejects unusable input with a message", "[refinement][bad-input]")
{
  Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 10);
  RefinementResult r = refineRigidTransform(a, a, Eigen::VectorXd::Zero(10), RigidTransform{});
  CHECK_FALSE(r.ok);
  CHECK_FALSE(r.message.empty());
  r = refineRigidTransform(a, a, Eigen::VectorXd::Ones(9), RigidTransform{});
  CHECK_FALSE(r.ok);
  RigidTransform bad;
  bad.translation[0] = std::numeric_limits<double>::infinity();
  r = refineRigidTransform(a, a, Eigen::VectorXd::Ones(10), bad);
  CHECK_FALSE(r.ok);
}

// The training loop on small generated problems: it learns, it is deterministic, and resuming
// from a checkpoint continues exactly where it stopped.
#include "test_support.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/cloud_scale.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/train/correspondence_dataset.h>
#include <pcl_dgr/train/trainer.h>

#include <Eigen/Geometry>

#include <filesystem>

using namespace pcl_dgr::train;

namespace {

// Correspondences of a rigidly moved random surface patch: inliers on a 3D sheet in 6D, outliers
// uniform, like putative FPFH matches.
CorrespondenceSet makeSet(std::uint64_t seed, int n, double inlier_ratio)
{
  pcl_dgr::core::CounterRng rng(seed, 0);
  CorrespondenceSet s;
  s.name = "generated" + std::to_string(seed);
  s.source.resize(3, n);
  s.target.resize(3, n);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(2.0 * rng.uniform(), Eigen::Vector3d(rng.uniform(), rng.uniform(), 1).normalized())
          .toRotationMatrix();
  T.topRightCorner<3, 1>() << rng.uniform(), rng.uniform(), rng.uniform();
  s.ground_truth = T;
  for (int i = 0; i < n; ++i) {
    // points on a wavy surface z = 0.2 sin(2x) cos(3y) over 3 x 3 m
    const double x = 3 * rng.uniform(), y = 3 * rng.uniform();
    const Eigen::Vector3d p(x, y, 0.2 * std::sin(2 * x) * std::cos(3 * y));
    s.source.col(i) = p.cast<float>();
    const bool inlier = rng.uniform() < inlier_ratio;
    const Eigen::Vector3d q =
        inlier ? Eigen::Vector3d(T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>())
               : Eigen::Vector3d(T.topLeftCorner<3, 3>() * Eigen::Vector3d(3 * rng.uniform(), 3 * rng.uniform(), 0.0) +
                                 T.topRightCorner<3, 1>());
    s.target.col(i) = q.cast<float>();
  }
  return s;
}

TrainOptions tinyOptions()
{
  TrainOptions o;
  o.architecture.name = "tiny";
  o.architecture.dimension = 6;
  o.architecture.encoder_channels = {4, 8};
  o.architecture.decoder_channels = {8, 8};
  o.architecture.block_kernels = {3, 1};
  o.architecture.down_kernels = {3};
  o.architecture.conv1_kernel = 3;
  o.voxel_size = 0.1;
  o.batch_size = 2;
  o.optimizer = "adam";
  o.learning_rate = 5e-3;
  o.seed = 3;
  return o;
}

std::vector<CorrespondenceSet> makeSets(int count, std::uint64_t seed)
{
  std::vector<CorrespondenceSet> sets;
  for (int i = 0; i < count; ++i)
    sets.push_back(makeSet(seed + static_cast<std::uint64_t>(i), 600, 0.3));
  return sets;
}

std::vector<float> weightsOf(const pcl_dgr::sparse::ResUNet& net)
{
  std::vector<float> w;
  for (const pcl_dgr::sparse::Parameter* p : net.stateTensors())
    w.insert(w.end(), p->data(), p->data() + p->numel());
  return w;
}

} // namespace

TEST_CASE("training separates inliers from outliers on held-out problems", "[train][trainer]")
{
  TrainOptions o = tinyOptions();
  o.epochs = 6;
  o.steps_per_epoch = 10;
  Trainer trainer(o, makeSets(12, 100));
  trainer.initialise();
  const std::vector<CorrespondenceSet> held_out = rotatedCopies(makeSets(4, 900), 1, 5, true);
  const Evaluation before = trainer.evaluate(held_out);
  EpochReport last;
  for (int e = 0; e < o.epochs; ++e)
    last = trainer.runEpoch(held_out);
  INFO("AUC before " << before.classifier.auc << ", after " << last.validation.classifier.auc);
  CHECK(last.validation.classifier.auc > 0.85);
  CHECK(last.validation.classifier.auc > before.classifier.auc + 0.2);
  CHECK(last.procrustes_valid_fraction > 0.0);
}

TEST_CASE("training is deterministic for a seed, and resume continues exactly", "[train][trainer]")
{
  TrainOptions o = tinyOptions();
  o.steps_per_epoch = 3;
  const auto sets = makeSets(6, 200);

  Trainer a(o, sets);
  a.initialise();
  a.runEpoch({});
  a.runEpoch({});
  Trainer b(o, sets);
  b.initialise();
  b.runEpoch({});
  b.runEpoch({});
  CHECK(weightsOf(a.network()) == weightsOf(b.network()));

  const auto dir = std::filesystem::temp_directory_path() / ("pcl_dgr_train_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string prefix = (dir / "ckpt").string();
  Trainer c(o, sets);
  c.initialise();
  c.runEpoch({});
  c.saveCheckpoint(prefix);
  Trainer d(o, sets);
  d.resume(prefix);
  CHECK(d.completedEpochs() == 1);
  d.runEpoch({});
  CHECK(weightsOf(d.network()) == weightsOf(a.network()));

  // A checkpoint of another architecture is refused with a clear error.
  TrainOptions other = o;
  other.architecture.encoder_channels = {4, 4};
  Trainer e(other, sets);
  CHECK_THROWS(e.resume(prefix));

  // Fine-tuning starts from a model's weights with a fresh optimiser at epoch 0; a model of
  // another architecture is refused.
  Trainer f(o, sets);
  f.initialiseFrom(prefix + ".pdgr");
  CHECK(f.completedEpochs() == 0);
  CHECK(weightsOf(f.network()) == weightsOf(c.network()));
  CHECK_THROWS(e.initialiseFrom(prefix + ".pdgr"));
}

TEST_CASE("pairs scaled automatically train as the inference voxelises them: objects scaled, rooms not",
          "[train][scale]")
{
  // The bunny (0.15 m) is scaled so that the voxel read off it becomes the training voxel, exactly
  // as an explicit scale of training voxel / automatic voxel would scale it.
  pcl_dgr::frontend::FrontEndOptions fe;
  fe.voxel_size = 0.05;
  const auto bunny = pcl_dgr::io::readPairList(pcl_dgr_test::dataFile("stanford_bunny/pairs.txt"));
  REQUIRE(!bunny.empty());
  const std::vector<pcl_dgr::io::RegistrationPair> one(bunny.begin(), bunny.begin() + 1);
  pcl_dgr::frontend::VoxelChoice choice;
  choice.preferred_voxel = fe.voxel_size;
  const double automatic = pcl_dgr::frontend::chooseVoxelSize(
      pcl_dgr::frontend::measureCloudScale(*pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(one[0].source_path)),
      pcl_dgr::frontend::measureCloudScale(*pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(one[0].target_path)), choice);
  REQUIRE(automatic > 0.001);
  REQUIRE(automatic < 0.004);
  const double expected = fe.voxel_size / automatic;
  const auto scaled = buildFromPairs(one, fe, kAutomaticScale);
  REQUIRE(scaled.size() == 1);
  const double t_ratio =
      scaled[0].ground_truth.topRightCorner<3, 1>().norm() / one[0].ground_truth.topRightCorner<3, 1>().norm();
  CHECK(t_ratio == Approx(expected).epsilon(0.011)); // the scale is rounded to 1 %
  CHECK(scaled[0].size() > 1000);                    // thousands of voxels at 5 cm, not the handful unscaled
  const auto unscaled = buildFromPairs(one, fe, 1.0);
  CHECK(unscaled[0].size() < 100);

  // A room fragment's automatic voxel snaps to the training voxel: it is not scaled.
  const auto rooms = pcl_dgr::io::readPairList(pcl_dgr_test::dataFile("3dmatch/pairs.txt"));
  REQUIRE(!rooms.empty());
  const std::vector<pcl_dgr::io::RegistrationPair> room(rooms.begin(), rooms.begin() + 1);
  const auto room_auto = buildFromPairs(room, fe, kAutomaticScale);
  CHECK(room_auto[0].ground_truth.isApprox(room[0].ground_truth));
}

// multiway_reconstruction: rebuilds a scene from its fragments with
// pcl::registration::DGRMultiwayRegistration and draws it from above.
//
// The PNG shows the fused cloud (one colour per fragment) seen along its axis of least extent
// (the vertical of a room), the estimated fragment positions as a black path and, when the scene
// has a true trajectory, the true positions (rigidly aligned onto the estimate) as green discs.
#include "common/cli.h"
#include "common/multiway_support.h"
#include "common/png_writer.h"

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/multiway/dgr_multiway_registration.h>
#include <pcl_dgr/evaluation/trajectory_error.h>

#include <pcl/console/print.h>

#include <Eigen/Eigenvalues>

#include <filesystem>
#include <iostream>

using namespace pcl_dgr_cli;
namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(Usage: multiway_reconstruction --scene DIR --png FILE [options]
       multiway_reconstruction FRAGMENT... --png FILE [options]

Registers the fragments with pcl::registration::DGRMultiwayRegistration, fuses them and writes a
top-down picture: the fused cloud coloured per fragment, the estimated fragment positions (black
path) and, with a true trajectory, the true positions aligned onto them (green discs).

Options:
  --scene DIR        DIR/fragments.txt and, if present, DIR/trajectory.log (true poses)
  --png FILE         the picture (required)
  --fused FILE       also write the fused cloud (PLY, or PCD if FILE ends in .pcd)
  --voxel METRES     voxel size (default 0.05)
  --size PIXELS      longer side of the picture (default 1200)
  --threads N        OpenMP threads (default: all)
  --version          print the version
  -h, --help         this help

Exit status: 0 every fragment placed, 3 some not placed (drawn without them), 1 runtime error,
2 usage error.
)";

} // namespace

int main(int argc, char** argv)
{
  return runMain("multiway_reconstruction", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help"}, {"scene", "png", "fused", "voxel", "size", "threads"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (!args.has("png"))
      throw UsageError("--png FILE is required");
    std::vector<std::string> files = args.positional();
    std::vector<Eigen::Matrix4d> truth;
    if (args.has("scene")) {
      if (!files.empty())
        throw UsageError("give either --scene or fragment files, not both");
      files = readFragmentList((fs::path(args.get("scene")) / "fragments.txt").string());
      const fs::path trajectory = fs::path(args.get("scene")) / "trajectory.log";
      if (fs::exists(trajectory))
        for (const auto& e : pcl_dgr::io::readGtLog(trajectory.string()))
          truth.push_back(e.transform);
    }
    if (files.size() < 2)
      throw UsageError("expected at least two fragments");
    const int size = static_cast<int>(args.getInt("size", 1200));
    if (size < 64 || size > 8192)
      throw UsageError("--size must be within [64, 8192]");
    pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

    pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ> multiway;
    pcl::registration::DGRMultiwayParameters params;
    params.pairwise = params.pairwiseFrom(pcl_dgr::DGRParameters::forVoxelSize(args.getDouble("voxel", 0.05)));
    params.pairwise.threads = static_cast<int>(args.getInt("threads", 0));
    multiway.setParameters(params);
    for (const std::string& f : files)
      multiway.addPointCloud(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(f));
    std::unique_ptr<ProgressBar> bar;
    multiway.setProgressCallback([&](std::size_t done, std::size_t total) {
      if (!bar)
        bar = std::make_unique<ProgressBar>(total, "pairs", true);
      bar->update(done);
    });
    const bool placed_all = multiway.compute();
    if (bar)
      bar->finish();
    const auto& result = multiway.getResult();
    if (multiway.getPoses().empty())
      throw std::runtime_error(result.message);
    std::cerr << result.message << "\n";
    const auto& poses = multiway.getPoses();
    const auto fused =
        fuseFragments<pcl::PointXYZ>(multiway.getVoxelisedClouds(), poses, result.placed, params.pairwise.voxel_size);
    if (args.has("fused"))
      pcl_dgr::io::savePointCloud(args.get("fused"), *fused);

    // The view: the two axes of largest extent of the fused cloud.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : *fused)
      mean += p.getVector3fMap().cast<double>();
    mean /= static_cast<double>(std::max<std::size_t>(fused->size(), 1));
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : *fused) {
      const Eigen::Vector3d d = p.getVector3fMap().cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Eigen::Vector3d u = eig.eigenvectors().col(2), v = eig.eigenvectors().col(1);
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : *fused) {
      const Eigen::Vector3d d = p.getVector3fMap().cast<double>() - mean;
      umin = std::min(umin, d.dot(u));
      umax = std::max(umax, d.dot(u));
      vmin = std::min(vmin, d.dot(v));
      vmax = std::max(vmax, d.dot(v));
    }
    const double margin = 0.3, extent = std::max(umax - umin, vmax - vmin) + 2 * margin;
    const double scale = size / extent;
    const int width = static_cast<int>((umax - umin + 2 * margin) * scale) + 1;
    const int height = static_cast<int>((vmax - vmin + 2 * margin) * scale) + 1;
    RgbImage image(width, height);
    auto pixel = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d d = p - mean;
      return std::make_pair(static_cast<int>((d.dot(u) - umin + margin) * scale),
                            height - 1 - static_cast<int>((d.dot(v) - vmin + margin) * scale));
    };
    for (const auto& p : *fused) {
      const auto [x, y] = pixel(p.getVector3fMap().cast<double>());
      image.set(x, y, {p.r, p.g, p.b});
    }
    if (truth.size() == poses.size() && std::count(result.placed.begin(), result.placed.end(), 1) > 0) {
      const auto ate = pcl_dgr::evaluation::absoluteTrajectoryError(poses, truth, result.placed);
      const Eigen::Matrix4d truth_to_estimate = ate.alignment.inverse();
      for (const auto& T : truth) {
        const auto [x, y] = pixel((truth_to_estimate * T).topRightCorner<3, 1>());
        image.disc(x, y, 6, {0, 160, 0});
      }
      std::cerr << "ATE RMSE " << ate.rmse << " m over " << std::count(result.placed.begin(), result.placed.end(), 1)
                << " placed fragments\n";
    }
    std::pair<int, int> previous{-1, -1};
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (!result.placed[k])
        continue;
      const auto xy = pixel(poses[k].topRightCorner<3, 1>());
      if (previous.first >= 0)
        image.line(previous.first, previous.second, xy.first, xy.second, {0, 0, 0});
      image.disc(xy.first, xy.second, 3, {0, 0, 0});
      previous = xy;
    }
    writePng(args.get("png"), image);
    std::cerr << "wrote " << args.get("png") << " (" << width << "x" << height << ")\n";
    return placed_all ? kOk : kNotConverged;
  });
}

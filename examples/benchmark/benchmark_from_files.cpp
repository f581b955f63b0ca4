#include "benchmark/benchmark_from_files.h"

#include "benchmark/benchmark_methods.h"

#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/transforms.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace pcl_dgr_bench {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string shellQuoted(const std::string& s)
{
  std::string out = "'";
  for (char c : s)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The 16 numbers after "transformation": in pcl_dgr_register's JSON.
bool parseTransformation(const std::string& json, Eigen::Matrix4d& T, bool& converged, double& confidence,
                         std::string& path, bool& unguided)
{
  const auto at = json.find("\"transformation\": [");
  if (at == std::string::npos)
    return false;
  std::istringstream ss(json.substr(at + 19));
  for (int i = 0; i < 16; ++i) {
    double v = 0.0;
    char sep = 0;
    if (!(ss >> v))
      return false;
    T(i / 4, i % 4) = v;
    ss >> sep;
  }
  converged = json.find("\"converged\": true") != std::string::npos;
  const auto c = json.find("\"confidence\": ");
  confidence = c == std::string::npos ? -1.0 : std::stod(json.substr(c + 14));
  const auto p = json.find("\"path\": \"");
  path = p == std::string::npos ? "cli" : json.substr(p + 9, json.find('"', p + 9) - (p + 9));
  unguided =
      json.find("(not used)\"") != std::string::npos || json.find("\"weighting\": \"none\"") != std::string::npos;
  return true;
}

} // namespace

std::vector<std::string> fromFilesMethodNames()
{
  std::vector<std::string> names = {"dgr_cli", "dgr"};
  if (open3dAvailable())
    for (const char* n : {"o3d_ransac_100k", "o3d_fgr"})
      names.push_back(n);
  return names;
}

std::string fromFilesMethodSettings(const std::string& method)
{
  if (method == "dgr_cli")
    return "the pcl_dgr_register process on the two files (start-up, reading, model set-up, registration, output)";
  if (method == "dgr")
    return "in this process: pcl_dgr::io::loadPointCloud of both files, then pcl::DGRRegistration with its defaults";
  if (method == "o3d_ransac_100k")
    return "Open3D: ReadPointCloud, VoxelDownSample, EstimateNormals, ComputeFPFHFeature, then "
           "RegistrationRANSACBasedOnFeatureMatching with the tutorial settings (100000 iterations)";
  if (method == "o3d_fgr")
    return "Open3D: ReadPointCloud, VoxelDownSample, EstimateNormals, ComputeFPFHFeature, then "
           "FastGlobalRegistrationBasedOnFeatureMatching with the tutorial settings";
  return "";
}

std::vector<ResultRow> runFromFiles(const std::vector<Problem>& problems, const std::vector<std::string>& methods,
                                    const FromFilesOptions& options,
                                    const std::function<void(const std::string&)>& progress)
{
  namespace fs = std::filesystem;
  fs::create_directories(options.scratch_dir);
  std::vector<ResultRow> rows;
  for (std::size_t p = 0; p < problems.size(); ++p) {
    const Problem& pr = problems[p];
    // A moved source is written to a file first, as a user's moved cloud would be (not timed).
    std::string source_path = pr.source_path;
    if (!pr.motion.isIdentity()) {
      const auto raw = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pr.source_path);
      Cloud moved;
      pcl::transformPointCloud(*raw, moved, pr.motion.cast<float>());
      source_path = (fs::path(options.scratch_dir) / ("source_" + std::to_string(p) + ".ply")).string();
      pcl_dgr::io::savePointCloud(source_path, moved);
    }
    for (const auto& method : methods) {
      ResultRow row;
      row.pair = pr.pair_name;
      row.rotation = pr.rotation;
      row.overlap = pr.overlap;
      const double voxel = options.voxel_size > 0.0 ? options.voxel_size : pr.voxel_size;
      row.voxel_size = voxel;
      row.method = method;
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      const auto t0 = Clock::now();
      if (method == "dgr_cli") {
        const std::string cmd =
            shellQuoted(options.register_tool) + " " + shellQuoted(source_path) + " " + shellQuoted(pr.target_path) +
            " --json" + (options.preset == "outdoor" ? " --preset outdoor" : "") +
            (options.voxel_size > 0.0 ? " --voxel " + std::to_string(options.voxel_size) : std::string()) + " --seed " +
            std::to_string(options.seed) + " --threads " + std::to_string(options.threads) + " 2>/dev/null";
        std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
        if (!pipe)
          throw std::runtime_error("cannot run " + options.register_tool);
        std::string json;
        char buffer[4096];
        std::size_t n = 0;
        while ((n = std::fread(buffer, 1, sizeof(buffer), pipe.get())) > 0)
          json.append(buffer, n);
        pipe.reset();
        row.seconds = since(t0);
        if (!parseTransformation(json, T, row.converged, row.confidence, row.path, row.unguided))
          throw std::runtime_error("pcl_dgr_register gave no pose for " + pr.pair_name + ": " + json.substr(0, 200));
      } else if (method == "dgr") {
        const auto src = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(source_path);
        const auto tgt = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pr.target_path);
        // The parameters pcl_dgr_register builds from the same options (its preset, then --voxel),
        // so that the two rows differ only by the process around them.
        pcl_dgr::DGRParameters params =
            pcl_dgr::DGRParameters::preset(options.preset == "outdoor" ? "outdoor" : "automatic");
        if (options.voxel_size > 0.0)
          params.voxel_size = options.voxel_size;
        params.seed = options.seed;
        params.threads = options.threads;
        pcl::DGRRegistration<pcl::PointXYZ> dgr(params);
        dgr.setInputSource(src);
        dgr.setInputTarget(tgt);
        Cloud aligned;
        dgr.align(aligned);
        row.seconds = since(t0);
        T = dgr.getResult().transformation;
        row.converged = dgr.hasConverged();
        row.confidence = dgr.getResult().confidence;
        row.confidence_features = dgr.getResult().confidence_features;
        row.path = pcl_dgr::core::toString(dgr.getPath());
        row.unguided = dgr.getResult().weights.empty();
        row.voxels_across = dgr.getResult().voxels_across;
        for (const auto& s : dgr.getResult().timings.stages)
          if (s.first != "total")
            row.timings.add(s.first, s.second);
      } else if (method.rfind("o3d_", 0) == 0) {
        row.converged = runOpen3dFromFiles(method, source_path, pr.target_path, voxel, options.seed, options.threads, T,
                                           row.timings);
        row.seconds = since(t0);
        row.path = method == "o3d_fgr" ? "fgr" : "ransac";
      } else {
        throw std::invalid_argument("method '" + method + "' has no from-files mode (" + [] {
          std::string all;
          for (const auto& n : fromFilesMethodNames())
            all += (all.empty() ? "" : ", ") + n;
          return all;
        }() + ")");
      }
      row.timings.add("wall_from_files", row.seconds);
      const Eigen::Matrix4d estimate = T * pr.motion, truth = pr.ground_truth * pr.motion;
      const pcl_dgr::evaluation::PoseError error = pcl_dgr::evaluation::poseError(estimate, truth);
      row.re_deg = error.rotation_deg;
      row.te_m = error.translation;
      row.success = options.criteria.success(row.re_deg, row.te_m, voxel);
      rows.push_back(row);
      if (progress)
        progress(method);
    }
  }
  return rows;
}

} // namespace pcl_dgr_bench

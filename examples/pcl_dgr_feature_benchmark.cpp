// pcl_dgr_feature_benchmark: FPFH against FCGF on the same pairs, each source moved before its
// features: feature-match recall, inlier ratio, time per cloud, and registration recall of the
// DGR pipeline with each descriptor.
#include "benchmark/benchmark_data.h"
#include "common/cli.h"

#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/registration/register_pair.h>

#include <pcl/console/print.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

using namespace pcl_dgr_cli;
namespace fe = pcl_dgr::frontend;
namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(Usage: pcl_dgr_feature_benchmark INPUT... [options]

Compares descriptors on the same pairs. Every source is moved (as read, before voxels and
features) by the identity and by --rotations seeded rigid motions; then, per descriptor:
  inlier ratio   share of nearest-descriptor matches (source -> target) within tau1 under the truth
  FMR            share of problems whose inlier ratio exceeds tau2 (feature-match recall)
  RR             registration recall of the DGR pipeline with that descriptor (RE < 15 deg, TE < 0.3 m
                 at 5 cm, scaled with the voxel), and how many poses it reported converged
  ms / cloud     descriptor time per cloud (voxels given), one cloud at a time
Rows by input and by overlap bin (share of source voxels within 1.5 voxels of a target voxel
under the truth).

Inputs (at least one, repeatable):
  --pairs FILE            a pair list (pairs.txt)
  --3dmatch DIR --gt-log FILE   fragments folder and its gt.log (3DMatch or 3DLoMatch)

Options:
  --descriptors LIST      fpfh,fcgf (default both)
  --fcgf-model FILE       FCGF network (default: the one shipped in the library)
  --voxel METRES          voxel size (default 0.05)
  --rotations K           seeded motions per source besides the unmoved one (default 1)
  --seed S                seed of the motions (default 0)
  --tau1 METRES           inlier distance (default 0.1, scaled with --voxel / 0.05)
  --tau2 F                inlier ratio for feature-match recall (default 0.05)
  --no-registration       descriptors only
  --limit N               only the first N pairs of each input
  --out DIR               results.md and results.csv (default feature_benchmark_out)
  --json                  print the summary as JSON
  --quiet                 no progress bar
  --version               print the version
  -h, --help              this help
Exit status: 0 done, 1 runtime error, 2 usage error.
)";

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<Eigen::Vector3f> readVoxels(const std::string& path, const Eigen::Matrix4d& motion, double voxel)
{
  const auto cloud = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(path);
  std::vector<Eigen::Vector3f> moved;
  moved.reserve(cloud->size());
  const Eigen::Matrix4f M = motion.cast<float>();
  for (const auto& p : *cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      moved.push_back(M.topLeftCorner<3, 3>() * p.getVector3fMap() + M.topRightCorner<3, 1>());
  const pcl::Indices keep = fe::voxelDownsampleIndices(fe::viewOf(moved), voxel);
  std::vector<Eigen::Vector3f> out;
  out.reserve(keep.size());
  for (const auto i : keep)
    out.push_back(moved[static_cast<std::size_t>(i)]);
  return out;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<Eigen::Vector3f>& points)
{
  auto c = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : points)
    c->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return c;
}

struct Row {
  std::string input, bin, descriptor;
  int problems = 0, fmr = 0, registered = 0, right = 0, converged = 0, wrong_converged = 0;
  double inlier_ratio_sum = 0.0;
  std::vector<double> ms_per_cloud;
};

std::string overlapBin(double overlap)
{
  if (overlap < 0.1)
    return "<10 %";
  if (overlap < 0.3)
    return "10-30 %";
  if (overlap < 0.6)
    return "30-60 %";
  return ">60 %";
}

std::string fixed(double v, int digits)
{
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

double median(std::vector<double> v)
{
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_feature_benchmark", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help", "json", "quiet", "no-registration"},
                    {"pairs", "3dmatch", "gt-log", "descriptors", "fcgf-model", "voxel", "rotations", "seed", "tau1",
                     "tau2", "limit", "out"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    const bool quiet = args.has("quiet");
    const double voxel = args.getDouble("voxel", 0.05);
    if (!(voxel > 0.0))
      throw UsageError("--voxel must be positive");
    const double tau1 = args.getDouble("tau1", 0.1 * voxel / 0.05), tau2 = args.getDouble("tau2", 0.05);
    const int rotations = static_cast<int>(args.getInt("rotations", 1));
    const std::uint64_t seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    const long limit = args.getInt("limit", 0);
    const bool registration = !args.has("no-registration");
    const std::vector<std::string> descriptors = splitList(args.get("descriptors", "fpfh,fcgf"));
    for (const auto& d : descriptors)
      if (d != "fpfh" && d != "fcgf")
        throw UsageError("--descriptors: '" + d + "' is neither fpfh nor fcgf");
    fe::FcgfNetwork::Ptr fcgf =
        args.has("fcgf-model") ? fe::FcgfNetwork::load(args.get("fcgf-model")) : fe::FcgfNetwork::embedded();
    if (!fcgf && std::count(descriptors.begin(), descriptors.end(), "fcgf"))
      throw UsageError("this build ships no FCGF model: give --fcgf-model FILE or --descriptors fpfh");

    // Inputs, each with a label.
    std::vector<std::pair<std::string, std::vector<pcl_dgr::io::RegistrationPair>>> inputs;
    for (const auto& f : allValues(argc, argv, "pairs"))
      inputs.emplace_back(fs::path(f).parent_path().filename().string() + "/" + fs::path(f).filename().string(),
                          pcl_dgr::io::readPairList(f));
    const auto dirs = allValues(argc, argv, "3dmatch"), logs = allValues(argc, argv, "gt-log");
    if (dirs.size() != logs.size())
      throw UsageError("every --3dmatch DIR needs its --gt-log FILE");
    for (std::size_t i = 0; i < dirs.size(); ++i)
      inputs.emplace_back(fs::path(logs[i]).parent_path().parent_path().filename().string() + " " +
                              fs::path(logs[i]).parent_path().filename().string(),
                          pcl_dgr::io::read3DMatchBenchmark(dirs[i], logs[i], true));
    if (inputs.empty())
      throw UsageError("no input: give --pairs FILE or --3dmatch DIR --gt-log FILE");
    for (auto& in : inputs)
      if (limit > 0 && static_cast<long>(in.second.size()) > limit)
        in.second.resize(static_cast<std::size_t>(limit));

    pcl_dgr::DGRParameters P = pcl_dgr::DGRParameters::forVoxelSize(voxel);
    const pcl_dgr::core::InlierWeighting::Ptr weighting = pcl_dgr::defaultWeighting();
    const pcl_dgr::evaluation::SuccessRule rule = pcl_dgr::evaluation::SuccessRule::inVoxels(voxel);

    std::size_t total = 0;
    for (const auto& in : inputs)
      total += in.second.size() * static_cast<std::size_t>(rotations + 1);
    ProgressBar bar(total, "problems", !quiet);
    std::map<std::string, Row> rows;
    std::vector<std::string> row_order;
    std::ostringstream csv;
    csv << "input,source,target,motion,overlap,descriptor,inlier_ratio,feature_ms_per_cloud,registered,right,converged,"
           "re_deg,te_m\n";
    std::size_t done = 0;
    for (const auto& [label, pairs] : inputs) {
      for (std::size_t pi = 0; pi < pairs.size(); ++pi) {
        const auto& pair = pairs[pi];
        for (int k = -1; k < rotations; ++k) {
          const Eigen::Matrix4d motion =
              k < 0 ? Eigen::Matrix4d::Identity() : pcl_dgr_bench::randomMotion(seed, pi, k, 5.0);
          const Eigen::Matrix4d truth = pair.ground_truth * motion.inverse(); // p_tgt = truth * p_src'
          const std::vector<Eigen::Vector3f> src = readVoxels(pair.source_path, motion, voxel);
          const std::vector<Eigen::Vector3f> tgt = readVoxels(pair.target_path, Eigen::Matrix4d::Identity(), voxel);
          // Overlap on the voxels: source voxels within 1.5 voxels of a target voxel under the truth.
          pcl::KdTreeFLANN<pcl::PointXYZ> tree;
          tree.setInputCloud(toCloud(tgt));
          const Eigen::Matrix3f R = truth.topLeftCorner<3, 3>().cast<float>();
          const Eigen::Vector3f t = truth.topRightCorner<3, 1>().cast<float>();
          int overlapping = 0;
          pcl::Indices nn(1);
          std::vector<float> d2(1);
          for (const auto& p : src) {
            const Eigen::Vector3f q = R * p + t;
            if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, nn, d2) == 1 && d2[0] < 2.25 * voxel * voxel)
              ++overlapping;
          }
          const double overlap = src.empty() ? 0.0 : static_cast<double>(overlapping) / src.size();
          for (const auto& descriptor : descriptors) {
            fe::FeatureMatrix fs_, ft_;
            std::vector<char> vs, vt;
            const auto t0 = Clock::now();
            if (descriptor == "fcgf") {
              fs_ = fcgf->describe(src, voxel);
              ft_ = fcgf->describe(tgt, voxel);
              vs.assign(src.size(), 1);
              vt.assign(tgt.size(), 1);
            } else {
              const fe::FpfhOptions fo = P.frontEndOptions().fpfh();
              fs_ = fe::describeFpfh(src, nullptr, Eigen::Vector3f::Zero(), fo, &vs);
              ft_ = fe::describeFpfh(tgt, nullptr, Eigen::Vector3f::Zero(), fo, &vt);
            }
            const double ms = 1000.0 * secondsSince(t0) / 2.0;
            const fe::FeatureMatches m = fe::matchFeatures(fs_, ft_, &vs, &vt);
            int inliers = 0;
            for (std::size_t c = 0; c < m.size(); ++c) {
              const Eigen::Vector3f q = R * src[static_cast<std::size_t>(m.source[c])] + t;
              inliers += (q - tgt[static_cast<std::size_t>(m.target[c])]).norm() < tau1 ? 1 : 0;
            }
            const double ratio = m.size() ? static_cast<double>(inliers) / m.size() : 0.0;
            bool right = false, converged = false;
            pcl_dgr::evaluation::PoseError err{};
            if (registration) {
              pcl_dgr::DGRParameters Q = P;
              Q.front_end.descriptor = descriptor == "fcgf" ? fe::Descriptor::Fcgf : fe::Descriptor::Fpfh;
              Q.front_end.downsample = false; // the voxels above are the clouds
              pcl_dgr::PairCloud a, b;
              a.points = fe::viewOf(src);
              b.points = fe::viewOf(tgt);
              pcl_dgr::PairContext context;
              context.weighting = weighting.get();
              context.fcgf = fcgf;
              const pcl_dgr::DGRResult r = pcl_dgr::registerPair(a, b, Q, context);
              err = pcl_dgr::evaluation::poseError(r.transformation, truth);
              right = rule.accepts(err);
              converged = r.converged;
            }
            for (const std::string& bin : {std::string("all"), overlapBin(overlap)}) {
              const std::string key = label + "|" + bin + "|" + descriptor;
              if (!rows.count(key))
                row_order.push_back(key);
              Row& row = rows[key];
              row.input = label;
              row.bin = bin;
              row.descriptor = descriptor;
              ++row.problems;
              row.inlier_ratio_sum += ratio;
              row.fmr += ratio > tau2 ? 1 : 0;
              row.ms_per_cloud.push_back(ms);
              if (registration) {
                ++row.registered;
                row.right += right ? 1 : 0;
                row.converged += converged ? 1 : 0;
                row.wrong_converged += converged && !right ? 1 : 0;
              }
            }
            csv << label << ',' << pair.source_path << ',' << pair.target_path << ',' << k + 1 << ',' << overlap << ','
                << descriptor << ',' << ratio << ',' << ms << ',' << registration << ',' << right << ',' << converged
                << ',' << err.rotation_deg << ',' << err.translation << '\n';
          }
          bar.update(++done);
        }
      }
    }
    bar.finish();

    const fs::path out = args.get("out", "feature_benchmark_out");
    fs::create_directories(out);
    std::sort(row_order.begin(), row_order.end(), [&](const std::string& x, const std::string& y) {
      const Row &a = rows[x], &b = rows[y];
      const auto rank = [](const std::string& bin) {
        return bin == "all" ? 0 : bin == "<10 %" ? 1 : bin == "10-30 %" ? 2 : bin == "30-60 %" ? 3 : 4;
      };
      return std::make_tuple(a.input, rank(a.bin), a.descriptor) < std::make_tuple(b.input, rank(b.bin), b.descriptor);
    });
    std::ostringstream md;
    md << "| input | overlap | descriptor | problems | inlier ratio | FMR | RR | converged (wrong) | ms / cloud |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    std::vector<std::string> summary;
    for (const auto& key : row_order) {
      const Row& r = rows[key];
      const double ir = r.inlier_ratio_sum / r.problems, fmr = static_cast<double>(r.fmr) / r.problems;
      const double rr = r.registered ? static_cast<double>(r.right) / r.registered : 0.0;
      md << "| " << r.input << " | " << r.bin << " | " << r.descriptor << " | " << r.problems << " | "
         << fixed(100 * ir, 1) << " % | " << fixed(100 * fmr, 1) << " % | "
         << (r.registered ? fixed(100 * rr, 1) + " %" : "-") << " | "
         << (r.registered ? std::to_string(r.converged) + " (" + std::to_string(r.wrong_converged) + ")" : "-") << " | "
         << fixed(median(r.ms_per_cloud), 1) << " |\n";
      JsonObject o;
      o.str("input", r.input).str("overlap", r.bin).str("descriptor", r.descriptor).num("problems", r.problems);
      o.num("inlier_ratio", ir).num("feature_match_recall", fmr).num("registration_recall", rr);
      o.num("converged", r.converged).num("wrong_converged", r.wrong_converged);
      o.num("median_ms_per_cloud", median(r.ms_per_cloud));
      summary.push_back(o.dump());
    }
    std::ofstream(out / "results.md") << "Voxel " << voxel << " m, tau1 " << tau1 << " m, tau2 " << tau2
                                      << ", motions per source: unmoved + " << rotations << " (seed " << seed << ")\n\n"
                                      << md.str();
    std::ofstream(out / "results.csv") << csv.str();
    if (args.has("json")) {
      std::cout << "[";
      for (std::size_t i = 0; i < summary.size(); ++i)
        std::cout << (i ? ", " : "") << summary[i];
      std::cout << "]\n";
    } else
      std::cout << md.str();
    return kOk;
  });
}

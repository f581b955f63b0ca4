// pcl_dgr_register: register SRC onto TGT with pcl::DGRRegistration and print the pose.
#include "common/cli.h"
#include "common/parameter_flags.h"

#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/version.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>

#include <filesystem>
#include <future>
#include <iostream>

using namespace pcl_dgr_cli;
namespace fs = std::filesystem;

namespace {

// Success in 3DMatch's terms carried to any scale: 0.3 m is 6 voxels of 5 cm.
constexpr double kSuccessVoxels = 6.0;

const char* kUsage = R"(Usage: pcl_dgr_register SRC TGT [options]

Registers the point cloud SRC onto TGT with Deep Global Registration and prints the 4x4
transformation T (row-major, p_tgt = T p_src). SRC and TGT are PLY or PCD files, ASCII or binary,
with float or double coordinates.

Options:
  --preset NAME        automatic (default: the voxel read off the clouds, from their point spacing
                       and size, 5 cm when near it), indoor (5 cm voxels) or outdoor (30 cm)
  --voxel METRES       voxel size (overrides the preset; every radius scales with it; 0: automatic)
  --descriptor NAME    fpfh (default) | fcgf (the learned descriptors of the shipped FCGF model)
  --weighting NAME     default | none | uniform | oracle (oracle needs a ground truth)
  --safeguard NAME     guided_ransac (default: guided by the network) | correspondence_ransac (the
                       reference: 80 000 uniform hypotheses) | prerejective
  --no-safeguard       never fall back to sample consensus (DGR path only)
  --refinement NAME    adam (the reference's optimiser) | irls | none
  --no-icp             skip the final ICP
  --mutual             keep only mutual nearest neighbours in feature space
  --seed N             seed of the random choices (default 0)
  --threads N          OpenMP threads (default: all)
  --gt FILE            ground-truth matrix file (16 or 12 numbers, p_tgt = T p_src): print RE/TE
  --gt-pairs FILE      look SRC TGT up in a pairs.txt and use its ground truth
  --save-aligned FILE  write SRC transformed by the estimate (PLY, or PCD if FILE ends in .pcd)
  --json               print one JSON object instead of text
  --quiet              no PCL warnings on stderr
  --version            print the version
  -h, --help           this help

Exit status: 0 converged, 3 ran but did not converge, 1 runtime error, 2 usage error.
)";

bool samePath(const std::string& a, const std::string& b)
{
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_register", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help", "json", "no-safeguard", "no-icp", "mutual", "quiet", "version"},
                    {"preset", "voxel", "descriptor", "weighting", "safeguard", "refinement", "seed", "threads", "gt",
                     "gt-pairs", "save-aligned"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (args.positional().size() != 2)
      throw UsageError("expected SRC and TGT, got " + std::to_string(args.positional().size()) + " file argument(s)");
    if (args.has("gt") && args.has("gt-pairs"))
      throw UsageError("use either --gt or --gt-pairs, not both");
    const std::string src_path = args.positional()[0], tgt_path = args.positional()[1];
    if (args.has("quiet") || args.has("json"))
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);

    pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::preset(args.get("preset", "automatic"));
    params.voxel_size = args.getDouble("voxel", params.voxel_size);
    params.safeguard.enabled = !args.has("no-safeguard");
    const std::string refinement = args.get("refinement", pcl_dgr::core::toString(params.refinement.options.solver));
    if (refinement == "none")
      params.refinement.enabled = false;
    else if (refinement == "adam")
      params.refinement.options.solver = pcl_dgr::core::RefinementSolver::Adam;
    else if (refinement == "irls")
      params.refinement.options.solver = pcl_dgr::core::RefinementSolver::Irls;
    else
      throw UsageError("--refinement must be 'adam', 'irls' or 'none'");
    params.icp.enabled = !args.has("no-icp");
    params.front_end.mutual_filter = args.has("mutual");
    const std::string descriptor = args.get("descriptor", "fpfh");
    if (descriptor == "fcgf")
      params.front_end.descriptor = pcl_dgr::frontend::Descriptor::Fcgf;
    else if (descriptor != "fpfh")
      throw UsageError("--descriptor must be 'fpfh' or 'fcgf'");
    params.seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    params.threads = static_cast<int>(args.getInt("threads", 0));
    try {
      pcl_dgr_cli::setParameter(params, "safeguard.method", args.get("safeguard", "guided_ransac"));
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    if (const std::string problem = params.validate(); !problem.empty())
      throw UsageError(problem);

    // Ground truth, if any.
    bool have_gt = false;
    Eigen::Matrix4d gt = Eigen::Matrix4d::Identity();
    if (args.has("gt")) {
      gt = pcl_dgr::io::readMatrix(args.get("gt"));
      have_gt = true;
    } else if (args.has("gt-pairs")) {
      for (const auto& p : pcl_dgr::io::readPairList(args.get("gt-pairs")))
        if (samePath(p.source_path, src_path) && samePath(p.target_path, tgt_path)) {
          gt = p.ground_truth;
          have_gt = true;
          break;
        }
      if (!have_gt)
        throw std::runtime_error("no line for '" + src_path + "' -> '" + tgt_path + "' in " + args.get("gt-pairs"));
    }

    const std::string weighting = args.get("weighting", "default");
    using Registration = pcl::DGRRegistration<pcl::PointXYZ>;
    Registration dgr(params);
    if (weighting == "none")
      dgr.setWeighting(nullptr);
    else if (weighting == "uniform")
      dgr.setWeighting(std::make_shared<pcl_dgr::core::UniformWeighting>());
    else if (weighting == "oracle") {
      if (!have_gt)
        throw UsageError("--weighting oracle needs --gt or --gt-pairs");
      dgr.setWeighting(std::make_shared<pcl_dgr::core::GroundTruthWeighting>(gt));
    } else if (weighting != "default")
      throw UsageError("unknown weighting '" + weighting + "'");

    // The two files are read at once: reading is mostly decoding and first touches of fresh
    // memory, which the second core does as well as the first.
    auto tgt_read =
        std::async(std::launch::async, [&] { return pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(tgt_path); });
    pcl::PointCloud<pcl::PointXYZ>::Ptr src;
    try {
      src = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(src_path);
    } catch (...) {
      tgt_read.wait();
      throw;
    }
    const auto tgt = tgt_read.get();
    if (src->empty())
      throw std::runtime_error("'" + src_path + "' contains no points");
    if (tgt->empty())
      throw std::runtime_error("'" + tgt_path + "' contains no points");

    dgr.setInputSource(src);
    dgr.setInputTarget(tgt);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    dgr.align(aligned);
    const pcl_dgr::DGRResult& r = dgr.getResult();

    if (args.has("save-aligned") && r.converged)
      pcl_dgr::io::savePointCloud(args.get("save-aligned"), aligned);

    namespace ev = pcl_dgr::evaluation;
    const ev::PoseError error = have_gt ? ev::poseError(r.transformation, gt) : ev::PoseError{};
    const double re = error.rotation_deg, te = error.translation;
    const ev::SuccessRule rule = ev::SuccessRule::inVoxels(r.voxel_size, kSuccessVoxels);

    if (args.has("json")) {
      JsonObject timings;
      for (const auto& s : r.timings.stages)
        timings.num(s.first, s.second);
      JsonObject out;
      out.str("source", src_path).str("target", tgt_path);
      out.raw("transformation", Json::matrix(r.transformation));
      out.boolean("converged", r.converged).str("path", pcl_dgr::core::toString(r.path)).str("message", r.message);
      out.str("weighting", r.weighting);
      out.num("num_source_points", static_cast<double>(r.num_source_points));
      out.num("num_target_points", static_cast<double>(r.num_target_points));
      out.num("voxel_size", r.voxel_size);
      out.num("global_voxel_size", r.global_voxel_size);
      out.num("automatic_voxel_size", r.automatic_voxel_size).num("voxels_across", r.voxels_across);
      out.num("num_correspondences", static_cast<double>(r.correspondences.size()));
      out.num("weight_sum", r.weight_sum).num("num_valid_weights", r.num_valid_weights);
      out.num("inlier_ratio", r.inlier_ratio).num("overlap", r.overlap).num("confidence", r.confidence);
      out.num("icp_iterations", r.icp_iterations);
      JsonObject features;
      const auto values = r.confidence_features.values();
      const auto names = pcl_dgr::core::ConfidenceFeatures::names();
      for (std::size_t k = 0; k < values.size(); ++k)
        features.num(names[k], values[k]);
      out.raw("confidence_features", features.dump());
      out.raw("timings_s", timings.dump());
      if (have_gt) {
        out.num("rotation_error_deg", re).num("translation_error_m", te);
        out.boolean("success_3dmatch", ev::SuccessRule::threeDMatch().accepts(error));
        out.boolean("success", rule.accepts(error));
      }
      std::cout << out.dump() << "\n";
    } else {
      std::cout << std::fixed << std::setprecision(6);
      std::cout << "transformation (p_tgt = T p_src):\n" << r.transformation << "\n";
      std::cout << "converged: " << (r.converged ? "yes" : "no") << " (confidence " << std::setprecision(3)
                << r.confidence << ")\npath: " << pcl_dgr::core::toString(r.path) << " (" << r.message << ")\n"
                << std::setprecision(6);
      std::cout << "weighting: " << r.weighting << "\nworking voxel: " << r.voxel_size
                << " m (read off the clouds: " << r.automatic_voxel_size << " m; the smaller cloud spans "
                << std::setprecision(1) << r.voxels_across << std::setprecision(6) << " voxels)"
                << "\npoints after downsampling: " << r.num_source_points << " / " << r.num_target_points
                << "\npose found at voxel size: " << r.global_voxel_size << " m"
                << "\ncorrespondences: " << r.correspondences.size() << "\ninlier ratio: " << std::setprecision(3)
                << r.inlier_ratio << "  overlap: " << r.overlap << "\n";
      if (have_gt)
        std::cout << "error vs ground truth: RE " << re << " deg, TE " << te << " m ("
                  << (rule.accepts(error) ? "success" : "failure") << " at " << rule.max_rotation_deg << " deg / "
                  << rule.max_translation << " m, i.e. " << kSuccessVoxels
                  << " working voxels: 3DMatch's 0.3 m at 5 cm)\n";
      std::cout << "time per stage (s):";
      for (const auto& s : r.timings.stages)
        std::cout << "  " << s.first << " " << std::setprecision(3) << s.second;
      std::cout << "\n";
    }
    return r.converged ? kOk : kNotConverged;
  });
}

#pragma once
/// @file Lists of registration pairs with ground truth: pairs.txt, 3DMatch gt.log, KITTI-style lists.

#include <pcl_dgr/io/point_cloud_io.h>

#include <Eigen/Core>

#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace io {

/// @brief One registration problem: register `source_path` onto `target_path`;
/// `ground_truth` maps source points into the target frame (p_tgt = T p_src).
struct RegistrationPair {
  std::string source_path;
  std::string target_path;
  Eigen::Matrix4d ground_truth = Eigen::Matrix4d::Identity();
  std::string name; ///< short label for tables, e.g. "cloud_bin_1->cloud_bin_0"
};

/// @brief Reads a pair list: one pair per line, `src tgt` followed by either 16 numbers (row-major
/// 4x4 T, the format of ../shared/data) or 12 numbers (row-major 3x4, KITTI pose style).
/// Relative paths are resolved against the list file's folder. Blank lines and '#' comments are
/// skipped. @throws IoError with the line number on malformed lines.
std::vector<RegistrationPair> readPairList(const std::string& path);

/// @brief Writes a pair list in the 16-number format, paths as given.
void writePairList(const std::string& path, const std::vector<RegistrationPair>& pairs);

/// @brief One entry of a 3DMatch/Redwood trajectory file: T maps fragment j into fragment i.
struct GtLogEntry {
  int i = 0, j = 0, n = 0;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
};

/// @brief Reads a gt.log file (5 lines per entry: `i j n`, then the 4x4 matrix).
std::vector<GtLogEntry> readGtLog(const std::string& path);

/// @brief Writes entries in the same format (also Open3D's trajectory .log: one `k k n` entry per
/// pose). Matrices are written with 17 significant digits so that a round trip is exact.
/// @throws IoError when the file cannot be written.
void writeGtLog(const std::string& path, const std::vector<GtLogEntry>& entries);

/// @brief Pairs of a 3DMatch-style benchmark: fragments `cloud_bin_K.ply` in `fragment_dir` and a
/// gt.log. Entry (i, j) becomes source cloud_bin_j, target cloud_bin_i, T = T_ij (p_i = T_ij p_j).
/// Entries whose fragments are missing are skipped when `skip_missing`, else an IoError is thrown.
std::vector<RegistrationPair> read3DMatchBenchmark(const std::string& fragment_dir, const std::string& gt_log_path,
                                                   bool skip_missing = false);

/// @brief Reads a 4x4 matrix (16 numbers, row-major, any whitespace) or a 3x4 one (12 numbers).
Eigen::Matrix4d readMatrix(const std::string& path);

} // namespace io
} // namespace pcl_dgr

PCL_DGR_API_END

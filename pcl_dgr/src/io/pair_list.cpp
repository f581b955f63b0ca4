#include <pcl_dgr/io/pair_list.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace pcl_dgr {
namespace io {

namespace fs = std::filesystem;

namespace {

std::string resolve(const fs::path& base, const std::string& p)
{
  const fs::path path(p);
  return path.is_absolute() ? path.string() : (base / path).lexically_normal().string();
}

bool fillMatrix(const std::vector<double>& v, Eigen::Matrix4d& T)
{
  if (v.size() != 16 && v.size() != 12)
    return false;
  T.setIdentity();
  const int rows = v.size() == 16 ? 4 : 3;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 4; ++c)
      T(r, c) = v[static_cast<size_t>(4 * r + c)];
  return T.allFinite();
}

std::string stem(const std::string& p) { return fs::path(p).stem().string(); }

} // namespace

std::vector<RegistrationPair> readPairList(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError("cannot open pair list '" + path + "'");
  const fs::path base = fs::path(path).parent_path();
  std::vector<RegistrationPair> pairs;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto hash = line.find('#');
    if (hash != std::string::npos)
      line.erase(hash);
    std::istringstream ss(line);
    RegistrationPair pair;
    if (!(ss >> pair.source_path))
      continue; // blank line
    if (!(ss >> pair.target_path))
      throw IoError(path + ":" + std::to_string(line_no) + ": expected 'src tgt' followed by 16 or 12 numbers");
    std::vector<double> values;
    std::string token;
    while (ss >> token) {
      try {
        size_t used = 0;
        values.push_back(std::stod(token, &used));
        if (used != token.size())
          throw std::invalid_argument(token);
      } catch (const std::exception&) {
        throw IoError(path + ":" + std::to_string(line_no) + ": '" + token + "' is not a number");
      }
    }
    if (!fillMatrix(values, pair.ground_truth))
      throw IoError(path + ":" + std::to_string(line_no) + ": expected 16 (4x4) or 12 (3x4) finite numbers, got " +
                    std::to_string(values.size()));
    pair.name = stem(pair.source_path) + "->" + stem(pair.target_path);
    pair.source_path = resolve(base, pair.source_path);
    pair.target_path = resolve(base, pair.target_path);
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

void writePairList(const std::string& path, const std::vector<RegistrationPair>& pairs)
{
  std::ofstream out(path);
  if (!out)
    throw IoError("cannot write pair list '" + path + "'");
  out << std::setprecision(17);
  for (const auto& p : pairs) {
    out << p.source_path << ' ' << p.target_path;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        out << ' ' << p.ground_truth(r, c);
    out << '\n';
  }
  if (!out)
    throw IoError("failed writing '" + path + "'");
}

std::vector<GtLogEntry> readGtLog(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError("cannot open gt.log '" + path + "'");
  std::vector<GtLogEntry> entries;
  GtLogEntry e;
  int entry_no = 0;
  while (in >> e.i >> e.j >> e.n) {
    ++entry_no;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        if (!(in >> e.transform(r, c)))
          throw IoError("'" + path + "': entry " + std::to_string(entry_no) + " has an incomplete 4x4 matrix");
    entries.push_back(e);
  }
  if (!in.eof())
    throw IoError("'" + path + "': malformed header line in entry " + std::to_string(entry_no + 1));
  return entries;
}

void writeGtLog(const std::string& path, const std::vector<GtLogEntry>& entries)
{
  std::ofstream out(path);
  if (!out)
    throw IoError("cannot write '" + path + "'");
  out << std::setprecision(17);
  for (const GtLogEntry& e : entries) {
    out << e.i << "\t" << e.j << "\t" << e.n << "\n";
    for (int r = 0; r < 4; ++r)
      out << e.transform(r, 0) << " " << e.transform(r, 1) << " " << e.transform(r, 2) << " " << e.transform(r, 3)
          << "\n";
  }
  if (!out)
    throw IoError("write failed: '" + path + "'");
}

std::vector<RegistrationPair> read3DMatchBenchmark(const std::string& fragment_dir, const std::string& gt_log_path,
                                                   bool skip_missing)
{
  std::vector<RegistrationPair> pairs;
  for (const GtLogEntry& e : readGtLog(gt_log_path)) {
    RegistrationPair p;
    p.source_path = (fs::path(fragment_dir) / ("cloud_bin_" + std::to_string(e.j) + ".ply")).string();
    p.target_path = (fs::path(fragment_dir) / ("cloud_bin_" + std::to_string(e.i) + ".ply")).string();
    p.ground_truth = e.transform;
    p.name = "cloud_bin_" + std::to_string(e.j) + "->cloud_bin_" + std::to_string(e.i);
    if (!fs::exists(p.source_path) || !fs::exists(p.target_path)) {
      if (skip_missing)
        continue;
      throw IoError("fragment missing for gt.log entry (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                    "): " + (fs::exists(p.source_path) ? p.target_path : p.source_path));
    }
    pairs.push_back(std::move(p));
  }
  return pairs;
}

Eigen::Matrix4d readMatrix(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw IoError("cannot open matrix file '" + path + "'");
  std::vector<double> v;
  double x;
  while (in >> x)
    v.push_back(x);
  if (!in.eof())
    throw IoError("'" + path + "': non-numeric content");
  Eigen::Matrix4d T;
  if (!fillMatrix(v, T))
    throw IoError("'" + path + "': expected 16 (4x4) or 12 (3x4) numbers, got " + std::to_string(v.size()));
  return T;
}

} // namespace io
} // namespace pcl_dgr

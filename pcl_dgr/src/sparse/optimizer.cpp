#include <pcl_dgr/sparse/optimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

namespace {
constexpr char kMagic[8] = {'P', 'D', 'G', 'R', 'O', 'P', 'T', '1'};

template <class T>
void put(std::ostream& o, const T& v)
{
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
T get(std::istream& i)
{
  T v;
  if (!i.read(reinterpret_cast<char*>(&v), sizeof(T)))
    throw std::runtime_error("optimizer state: truncated stream");
  return v;
}
void putStr(std::ostream& o, const std::string& s)
{
  put<uint32_t>(o, static_cast<uint32_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}
std::string getStr(std::istream& i)
{
  const uint32_t n = get<uint32_t>(i);
  if (n > (1u << 20))
    throw std::runtime_error("optimizer state: corrupt string length");
  std::string s(n, '\0');
  if (n && !i.read(&s[0], n))
    throw std::runtime_error("optimizer state: truncated stream");
  return s;
}

// Element-wise updates of all parameters in one parallel region (one barrier per step instead of one
// per tensor), in fixed blocks; elements are independent, so results never depend on the threads.
struct Block {
  size_t param;
  int64_t begin, end;
};

template <class Fn>
void forAllElements(const std::vector<Parameter*>& params, const std::vector<char>& active, Fn fn)
{
  constexpr int64_t kBlock = 1 << 15;
  std::vector<Block> blocks;
  int64_t total = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    if (!active[i])
      continue;
    const int64_t n = params[i]->numel();
    total += n;
    for (int64_t b = 0; b < n; b += kBlock)
      blocks.push_back({i, b, std::min(n, b + kBlock)});
  }
  const int64_t nb = static_cast<int64_t>(blocks.size());
  (void)total;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (total > (1 << 17))
#endif
  for (int64_t b = 0; b < nb; ++b)
    fn(blocks[static_cast<size_t>(b)].param, blocks[static_cast<size_t>(b)].begin, blocks[static_cast<size_t>(b)].end);
}
} // namespace

bool gradientsFinite(const std::vector<Parameter*>& params)
{
  for (Parameter* p : params)
    if (p->hasGrad()) {
      const float* g = p->grad();
      for (int64_t i = 0; i < p->numel(); ++i)
        if (!std::isfinite(g[i]))
          return false;
    }
  return true;
}

Optimizer::Optimizer(std::vector<Parameter*> params, double lr)
    : params_(std::move(params)), lr_(lr), state_(params_.size()), steps_(params_.size(), 0)
{
  for (Parameter* p : params_)
    if (!p)
      throw std::invalid_argument("Optimizer: null parameter");
}

void Optimizer::zeroGrad()
{
  for (Parameter* p : params_)
    p->zeroGrad();
}

void Optimizer::saveState(std::ostream& out) const
{
  out.write(kMagic, 8);
  putStr(out, type());
  put<double>(out, lr_);
  put<uint32_t>(out, static_cast<uint32_t>(params_.size()));
  for (size_t i = 0; i < params_.size(); ++i) {
    putStr(out, params_[i]->name());
    put<int64_t>(out, params_[i]->numel());
    put<int64_t>(out, steps_[i]);
    put<uint32_t>(out, static_cast<uint32_t>(state_[i].size()));
    for (const auto& b : state_[i])
      out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size() * sizeof(float)));
  }
  if (!out)
    throw std::runtime_error("optimizer state: write failed");
}

void Optimizer::loadState(std::istream& in)
{
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0)
    throw std::runtime_error("optimizer state: bad magic (not a pcl_dgr optimizer state)");
  const std::string t = getStr(in);
  if (t != type())
    throw std::runtime_error("optimizer state: saved by '" + t + "', loading into '" + type() + "'");
  const double lr = get<double>(in);
  const uint32_t n = get<uint32_t>(in);
  if (n != params_.size())
    throw std::runtime_error("optimizer state: " + std::to_string(n) + " parameters, optimizer has " +
                             std::to_string(params_.size()));
  std::vector<std::vector<std::vector<float>>> state(params_.size());
  std::vector<int64_t> steps(params_.size());
  for (size_t i = 0; i < params_.size(); ++i) {
    const std::string name = getStr(in);
    const int64_t numel = get<int64_t>(in);
    if (name != params_[i]->name() || numel != params_[i]->numel())
      throw std::runtime_error("optimizer state: parameter " + std::to_string(i) + " is '" + name + "' (" +
                               std::to_string(numel) + "), expected '" + params_[i]->name() + "' (" +
                               std::to_string(params_[i]->numel()) + ")");
    steps[i] = get<int64_t>(in);
    const uint32_t nb = get<uint32_t>(in);
    if (nb != 0 && nb != static_cast<uint32_t>(buffersPerParam()))
      throw std::runtime_error("optimizer state: wrong buffer count for '" + name + "'");
    state[i].resize(nb);
    for (auto& b : state[i]) {
      b.resize(static_cast<size_t>(numel));
      if (numel && !in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(numel * sizeof(float))))
        throw std::runtime_error("optimizer state: truncated stream");
    }
  }
  lr_ = lr;
  state_ = std::move(state);
  steps_ = std::move(steps);
}

SGD::SGD(std::vector<Parameter*> params, double lr, double momentum, double weight_decay, double dampening,
         bool nesterov)
    : Optimizer(std::move(params), lr), momentum_(momentum), weight_decay_(weight_decay), dampening_(dampening),
      nesterov_(nesterov)
{
  if (lr < 0 || momentum < 0 || weight_decay < 0)
    throw std::invalid_argument("SGD: negative hyper-parameter");
}

void SGD::step()
{
  const size_t np = params_.size();
  std::vector<char> active(np, 0), first(np, 0);
  std::vector<float*> w(np, nullptr), buf(np, nullptr);
  std::vector<const float*> g(np, nullptr);
  for (size_t i = 0; i < np; ++i) {
    Parameter& p = *params_[i];
    if (p.gradBuffer().empty() || p.numel() == 0)
      continue; // no gradient yet: skipped, as PyTorch skips p.grad is None
    active[i] = 1;
    w[i] = p.data(); // copies mapped values on the first write
    g[i] = p.gradBuffer().data();
    if (momentum_ != 0.0) {
      first[i] = state_[i].empty();
      if (first[i])
        state_[i].assign(1, std::vector<float>(static_cast<size_t>(p.numel()), 0.0f));
      buf[i] = state_[i][0].data();
    }
    ++steps_[i];
  }
  const float wd = static_cast<float>(weight_decay_), lr = static_cast<float>(lr_);
  const float mom = static_cast<float>(momentum_), damp = static_cast<float>(1.0 - dampening_);
  const bool nest = nesterov_, plain = momentum_ == 0.0;
  forAllElements(params_, active, [&](size_t i, int64_t j0, int64_t j1) {
    float* wi = w[i];
    const float* gi = g[i];
    if (plain) {
      for (int64_t j = j0; j < j1; ++j)
        wi[j] -= lr * (gi[j] + wd * wi[j]);
      return;
    }
    float* bi = buf[i];
    const bool f = first[i] != 0;
    for (int64_t j = j0; j < j1; ++j) {
      const float d = gi[j] + wd * wi[j];
      bi[j] = f ? d : mom * bi[j] + damp * d;
      wi[j] -= lr * (nest ? d + mom * bi[j] : bi[j]);
    }
  });
}

Adam::Adam(std::vector<Parameter*> params, double lr, std::pair<double, double> betas, double eps, double weight_decay)
    : Optimizer(std::move(params), lr), beta1_(betas.first), beta2_(betas.second), eps_(eps),
      weight_decay_(weight_decay)
{
  if (lr < 0 || beta1_ < 0 || beta1_ >= 1 || beta2_ < 0 || beta2_ >= 1 || eps < 0 || weight_decay < 0)
    throw std::invalid_argument("Adam: hyper-parameter out of range");
}

void Adam::step()
{
  const size_t np = params_.size();
  std::vector<char> active(np, 0);
  std::vector<float*> w(np, nullptr), m(np, nullptr), v(np, nullptr);
  std::vector<const float*> g(np, nullptr);
  std::vector<float> step_size(np, 0.0f), sqrt_bc2(np, 1.0f);
  for (size_t i = 0; i < np; ++i) {
    Parameter& p = *params_[i];
    if (p.gradBuffer().empty() || p.numel() == 0)
      continue;
    active[i] = 1;
    if (state_[i].empty())
      state_[i].assign(2, std::vector<float>(static_cast<size_t>(p.numel()), 0.0f));
    const int64_t t = ++steps_[i];
    w[i] = p.data();
    g[i] = p.gradBuffer().data();
    m[i] = state_[i][0].data();
    v[i] = state_[i][1].data();
    const double bc1 = 1.0 - std::pow(beta1_, static_cast<double>(t));
    const double bc2 = 1.0 - std::pow(beta2_, static_cast<double>(t));
    step_size[i] = static_cast<float>(lr_ / bc1);
    sqrt_bc2[i] = static_cast<float>(std::sqrt(bc2));
  }
  const float b1 = static_cast<float>(beta1_), b2 = static_cast<float>(beta2_);
  const float eps = static_cast<float>(eps_), wd = static_cast<float>(weight_decay_);
  forAllElements(params_, active, [&](size_t i, int64_t j0, int64_t j1) {
    float* wi = w[i];
    const float* gi = g[i];
    float* mi = m[i];
    float* vi = v[i];
    const float ss = step_size[i], sb = sqrt_bc2[i];
    for (int64_t j = j0; j < j1; ++j) {
      const float d = gi[j] + wd * wi[j];
      mi[j] = b1 * mi[j] + (1.0f - b1) * d;
      vi[j] = b2 * vi[j] + (1.0f - b2) * d * d;
      wi[j] -= ss * mi[j] / (std::sqrt(vi[j]) / sb + eps);
    }
  });
}

} // namespace sparse
} // namespace pcl_dgr

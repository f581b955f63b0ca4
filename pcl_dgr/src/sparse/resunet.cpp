#include <pcl_dgr/sparse/activation.h>
#include <pcl_dgr/sparse/resunet.h>
#include <pcl_dgr/splitmix64.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

// ------------------------------------------------------------------------------------------------
// Configuration

namespace {
constexpr int kMaxChannels = 1 << 16;
constexpr int kMaxLevels = 8;

std::string joinInts(const std::vector<int>& v)
{
  std::string s;
  for (size_t i = 0; i < v.size(); ++i)
    s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

int parseInt(const std::string& key, const std::string& s)
{
  if (s.empty() || s.size() > 10)
    throw std::invalid_argument("ResUNetConfig: bad integer for '" + key + "': '" + s + "'");
  size_t pos = 0;
  long v = 0;
  try {
    v = std::stol(s, &pos);
  } catch (const std::exception&) {
    throw std::invalid_argument("ResUNetConfig: bad integer for '" + key + "': '" + s + "'");
  }
  if (pos != s.size() || v < -(1L << 30) || v > (1L << 30))
    throw std::invalid_argument("ResUNetConfig: bad integer for '" + key + "': '" + s + "'");
  return static_cast<int>(v);
}

float parseFloat(const std::string& key, const std::string& s)
{
  char* end = nullptr;
  const float v = std::strtof(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    throw std::invalid_argument("ResUNetConfig: bad number for '" + key + "': '" + s + "'");
  return v;
}

std::vector<int> parseInts(const std::string& key, const std::string& s)
{
  std::vector<int> v;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    const size_t end = comma == std::string::npos ? s.size() : comma;
    v.push_back(parseInt(key, s.substr(start, end - start)));
    if (v.size() > static_cast<size_t>(kMaxLevels))
      throw std::invalid_argument("ResUNetConfig: too many values for '" + key + "'");
    if (comma == std::string::npos)
      break;
    start = comma + 1;
  }
  return v;
}

std::string formatFloat(float f)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", static_cast<double>(f));
  return buf;
}

int64_t convParams(int64_t volume, int64_t cin, int64_t cout) { return volume * cin * cout; }
} // namespace

void ResUNetConfig::validate() const
{
  auto fail = [](const std::string& m) { throw std::invalid_argument("ResUNetConfig: " + m); };
  if (dimension < 1 || dimension > kMaxDimension)
    fail("dimension must be in 1..6");
  if (in_channels < 1 || in_channels > kMaxChannels || out_channels < 1 || out_channels > kMaxChannels)
    fail("in/out channels must be in 1..65536");
  const int L = levels();
  if (L < 2 || L > kMaxLevels)
    fail("levels (encoder_channels) must be in 2..8");
  if (static_cast<int>(decoder_channels.size()) != L || static_cast<int>(block_kernels.size()) != L)
    fail("encoder_channels, decoder_channels and block_kernels must have one entry per level");
  if (static_cast<int>(down_kernels.size()) != L - 1)
    fail("down_kernels must have one entry per level after the first");
  for (int k : down_kernels)
    if (k < 1 || k % 2 == 0 || k > 9)
      fail("kernel sizes must be odd, 1..9");
  for (int l = 0; l < L; ++l) {
    if (encoder_channels[l] < 1 || encoder_channels[l] > kMaxChannels || decoder_channels[l] < 1 ||
        decoder_channels[l] > kMaxChannels)
      fail("channel counts must be in 1..65536");
    if (block_kernels[l] < 1 || block_kernels[l] % 2 == 0 || block_kernels[l] > 9)
      fail("kernel sizes must be odd, 1..9");
  }
  if (conv1_kernel < 1 || conv1_kernel % 2 == 0 || conv1_kernel > 9)
    fail("conv1_kernel must be odd, 1..9");
  if (!(bn_eps > 0.0f) || !(bn_momentum >= 0.0f && bn_momentum <= 1.0f))
    fail("bn_eps must be > 0 and bn_momentum in [0, 1]");
  // Kernel volumes must stay addressable (kernelVolume throws beyond 2^31).
  kernelVolume(conv1_kernel, dimension);
  for (int k : block_kernels)
    kernelVolume(k, dimension);
  for (int k : down_kernels)
    kernelVolume(k, dimension);
  // Guard against absurd sizes before anything allocates (model files are untrusted).
  if (storedFloatCount() > (int64_t(1) << 36))
    fail("network too large");
}

int64_t ResUNetConfig::parameterCount() const
{
  const int L = levels();
  const int D = dimension;
  const auto vol = [&](int k) { return k == 1 ? int64_t(1) : kernelVolume(k, D); };
  const auto& E = encoder_channels;
  const auto& T = decoder_channels;
  int64_t n = 0;
  auto block = [&](int64_t c, int k) { return 2 * convParams(vol(k), c, c) + 4 * c; };
  for (int l = 0; l < L; ++l) {
    const int64_t cin = l == 0 ? in_channels : E[l - 1];
    // conv1 with kernel 1 is a 2-D kernel (1x1 stride 1); strided convs always have K >= 1 rows.
    const int64_t v = l == 0 ? vol(conv1_kernel) : kernelVolume(down_kernels[l - 1], D);
    n += convParams(v, cin, E[l]) + 2 * E[l] + block(E[l], block_kernels[l]);
  }
  for (int l = L - 1; l >= 1; --l) {
    const int64_t cin = l == L - 1 ? E[L - 1] : T[l + 1] + E[l];
    // The decoder block after the transposed conv out of level l runs at level l - 1's stride.
    n += convParams(kernelVolume(down_kernels[l - 1], D), cin, T[l]) + 2 * T[l] + block(T[l], block_kernels[l - 1]);
  }
  n += convParams(1, T[1] + E[0], T[0]);
  n += convParams(1, T[0], out_channels) + out_channels;
  return n;
}

int64_t ResUNetConfig::storedFloatCount() const
{
  int64_t bn = 0;
  const int L = levels();
  for (int l = 0; l < L; ++l)
    bn += 2 * 3 * encoder_channels[l]; // norm + block.norm1 + block.norm2, 2 running stats each
  for (int l = 1; l < L; ++l)
    bn += 2 * 3 * decoder_channels[l];
  return parameterCount() + bn;
}

std::string ResUNetConfig::toString() const
{
  std::ostringstream s;
  s << "name=" << name << ";D=" << dimension << ";in=" << in_channels << ";out=" << out_channels
    << ";conv1=" << conv1_kernel << ";enc=" << joinInts(encoder_channels) << ";dec=" << joinInts(decoder_channels)
    << ";block_kernels=" << joinInts(block_kernels) << ";down_kernels=" << joinInts(down_kernels)
    << ";normalize=" << (normalize_output ? 1 : 0) << ";bn_eps=" << formatFloat(bn_eps)
    << ";bn_momentum=" << formatFloat(bn_momentum);
  return s.str();
}

ResUNetConfig ResUNetConfig::fromString(const std::string& text)
{
  if (text.size() > 4096)
    throw std::invalid_argument("ResUNetConfig: description too long");
  std::map<std::string, std::string> kv;
  size_t start = 0;
  while (start < text.size()) {
    size_t semi = text.find(';', start);
    if (semi == std::string::npos)
      semi = text.size();
    const std::string item = text.substr(start, semi - start);
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("ResUNetConfig: malformed item '" + item + "'");
    if (!kv.emplace(item.substr(0, eq), item.substr(eq + 1)).second)
      throw std::invalid_argument("ResUNetConfig: duplicate key '" + item.substr(0, eq) + "'");
    start = semi + 1;
  }
  auto get = [&](const char* key) -> const std::string& {
    auto it = kv.find(key);
    if (it == kv.end())
      throw std::invalid_argument(std::string("ResUNetConfig: missing key '") + key + "'");
    return it->second;
  };
  ResUNetConfig c;
  c.name = get("name");
  c.dimension = parseInt("D", get("D"));
  c.in_channels = parseInt("in", get("in"));
  c.out_channels = parseInt("out", get("out"));
  c.conv1_kernel = parseInt("conv1", get("conv1"));
  c.encoder_channels = parseInts("enc", get("enc"));
  c.decoder_channels = parseInts("dec", get("dec"));
  c.block_kernels = parseInts("block_kernels", get("block_kernels"));
  c.down_kernels = parseInts("down_kernels", get("down_kernels"));
  c.normalize_output = parseInt("normalize", get("normalize")) != 0;
  c.bn_eps = parseFloat("bn_eps", get("bn_eps"));
  c.bn_momentum = parseFloat("bn_momentum", get("bn_momentum"));
  if (kv.size() != 12)
    throw std::invalid_argument("ResUNetConfig: unknown keys in '" + text + "'");
  c.validate();
  return c;
}

bool ResUNetConfig::operator==(const ResUNetConfig& o) const
{
  return name == o.name && dimension == o.dimension && in_channels == o.in_channels && out_channels == o.out_channels &&
         conv1_kernel == o.conv1_kernel && encoder_channels == o.encoder_channels &&
         decoder_channels == o.decoder_channels && block_kernels == o.block_kernels && down_kernels == o.down_kernels &&
         normalize_output == o.normalize_output && bn_eps == o.bn_eps && bn_momentum == o.bn_momentum;
}

namespace {
ResUNetConfig namedConfig(const char* name, int dimension, int in_channels, int out_channels, int conv1_kernel)
{
  ResUNetConfig c;
  c.name = name;
  c.dimension = dimension;
  c.in_channels = in_channels;
  c.out_channels = out_channels;
  c.conv1_kernel = conv1_kernel;
  return c;
}
} // namespace

ResUNetConfig ResUNetConfig::exactResUNetBN2C(int dimension, int in_channels, int out_channels, int conv1_kernel)
{
  ResUNetConfig c = namedConfig("ResUNetBN2C", dimension, in_channels, out_channels, conv1_kernel);
  c.encoder_channels = {32, 64, 128, 256};
  c.decoder_channels = {64, 64, 64, 128};
  c.block_kernels = {3, 3, 3, 3};
  c.down_kernels = {3, 3, 3};
  c.normalize_output = dimension == 3; // FCGF normalises its features, the inlier network does not
  c.validate();
  return c;
}

ResUNetConfig ResUNetConfig::compact(int dimension, int in_channels, int out_channels, int conv1_kernel)
{
  ResUNetConfig c = namedConfig("compact", dimension, in_channels, out_channels, conv1_kernel);
  // Measured on 6-D correspondence sets (docs/sparse_engine.md): with 90-97 % outliers the stride-8
  // neighbourhoods are dense (about 40 neighbours per point against 1-4 at strides 1-4), so the
  // coarsest level uses pointwise blocks; its context comes from the 3^D strided and transposed
  // convolutions. 32 channels at strides 2-4 keep forward at 5k points near 10-15 ms on one core.
  // (block_kernels are per stride: the decoder blocks at strides 4, 2, 1 use kernel 3.)
  c.encoder_channels = {16, 32, 32, 48};
  c.decoder_channels = {32, 32, 32, 32};
  c.block_kernels = {3, 3, 3, 1};
  c.down_kernels = {3, 3, 3};
  c.normalize_output = false;
  c.validate();
  return c;
}

ResUNetConfig ResUNetConfig::small(int dimension, int in_channels, int out_channels, int conv1_kernel)
{
  ResUNetConfig c = compact(dimension, in_channels, out_channels, conv1_kernel);
  c.name = "small";
  // Trained side by side with compact on 1200 synthetic pairs (15 epochs): validation AUC 0.84-0.87
  // for both, so the smaller model ships (14 MiB instead of 54 MiB, forward about 2x faster).
  c.encoder_channels = {8, 16, 16, 32};
  c.decoder_channels = {16, 16, 16, 16};
  c.validate();
  return c;
}

// ------------------------------------------------------------------------------------------------
// Network

struct ResUNet::Tape {
  struct LevelTape {
    ConvolutionCache conv;
    BatchNormCache norm;
    BasicBlockCache block;
  };
  std::vector<LevelTape> enc, dec;
  ConvolutionCache conv1_tr, final;
  FeatureMatrix conv1_tr_out; // after ReLU
  FeatureMatrix pre_normalize;
  int64_t output_rows = 0;
};

namespace {
ConvolutionSpec convSpec(int D, int cin, int cout, int k, int stride, bool transposed, bool bias = false)
{
  ConvolutionSpec s;
  s.dimension = D;
  s.in_channels = cin;
  s.out_channels = cout;
  s.kernel_size = k;
  s.stride = stride;
  s.transposed = transposed;
  s.bias = bias;
  return s;
}
} // namespace

ResUNet::ResUNet(const ResUNetConfig& config, bool allocate) : config_(config)
{
  config_.validate();
  const int L = config_.levels(), D = config_.dimension;
  const auto& E = config_.encoder_channels;
  const auto& T = config_.decoder_channels;
  const float eps = config_.bn_eps, mom = config_.bn_momentum;
  enc_.resize(static_cast<size_t>(L));
  dec_.resize(static_cast<size_t>(L));
  for (int l = 0; l < L; ++l) {
    const std::string n = std::to_string(l + 1);
    const int cin = l == 0 ? config_.in_channels : E[l - 1];
    const int k = l == 0 ? config_.conv1_kernel : config_.down_kernels[static_cast<size_t>(l - 1)];
    Level& lv = enc_[static_cast<size_t>(l)];
    lv.conv = std::make_unique<Convolution>("conv" + n, convSpec(D, cin, E[l], k, l == 0 ? 1 : 2, false), allocate);
    lv.norm = std::make_unique<BatchNorm>("norm" + n, E[l], eps, mom, allocate);
    lv.block = std::make_unique<BasicBlock>("block" + n, D, E[l], config_.block_kernels[static_cast<size_t>(l)], eps,
                                            mom, allocate);
  }
  for (int l = L - 1; l >= 1; --l) {
    const std::string n = std::to_string(l + 1);
    const int cin = l == L - 1 ? E[L - 1] : T[l + 1] + E[l];
    Level& lv = dec_[static_cast<size_t>(l)];
    lv.conv = std::make_unique<Convolution>(
        "conv" + n + "_tr", convSpec(D, cin, T[l], config_.down_kernels[static_cast<size_t>(l - 1)], 2, true),
        allocate);
    lv.norm = std::make_unique<BatchNorm>("norm" + n + "_tr", T[l], eps, mom, allocate);
    lv.block = std::make_unique<BasicBlock>("block" + n + "_tr", D, T[l],
                                            config_.block_kernels[static_cast<size_t>(l - 1)], eps, mom, allocate);
  }
  conv1_tr_ = std::make_unique<Convolution>("conv1_tr", convSpec(D, T[1] + E[0], T[0], 1, 1, false), allocate);
  final_ = std::make_unique<Convolution>("final", convSpec(D, T[0], config_.out_channels, 1, 1, false, true), allocate);
}

ResUNet::~ResUNet() = default;

void ResUNet::collect(std::vector<Parameter*>& out) const
{
  // State-dict order of the reference module: conv1, norm1, block1, conv2, ..., conv4_tr, ...
  const int L = config_.levels();
  for (int l = 0; l < L; ++l) {
    const Level& lv = enc_[static_cast<size_t>(l)];
    lv.conv->collectParameters(out);
    lv.norm->collectParameters(out);
    lv.block->collectParameters(out);
  }
  for (int l = L - 1; l >= 1; --l) {
    const Level& lv = dec_[static_cast<size_t>(l)];
    lv.conv->collectParameters(out);
    lv.norm->collectParameters(out);
    lv.block->collectParameters(out);
  }
  conv1_tr_->collectParameters(out);
  final_->collectParameters(out);
}

std::vector<Parameter*> ResUNet::stateTensors()
{
  std::vector<Parameter*> all;
  collect(all);
  return all;
}

std::vector<const Parameter*> ResUNet::stateTensors() const
{
  std::vector<Parameter*> all;
  collect(all);
  return std::vector<const Parameter*>(all.begin(), all.end());
}

std::vector<Parameter*> ResUNet::parameters()
{
  std::vector<Parameter*> all, trainable;
  collect(all);
  for (Parameter* p : all)
    if (p->trainable())
      trainable.push_back(p);
  return trainable;
}

Parameter* ResUNet::findTensor(const std::string& name)
{
  for (Parameter* p : stateTensors())
    if (p->name() == name)
      return p;
  return nullptr;
}

int64_t ResUNet::parameterCount() const
{
  int64_t n = 0;
  for (const Parameter* p : stateTensors())
    if (p->trainable())
      n += p->numel();
  return n;
}

void ResUNet::setBatchNormMomentum(float momentum)
{
  config_.bn_momentum = momentum;
  for (auto* levels : {&enc_, &dec_})
    for (Level& lv : *levels)
      if (lv.norm) {
        lv.norm->setMomentum(momentum);
        lv.block->norm1.setMomentum(momentum);
        lv.block->norm2.setMomentum(momentum);
      }
}

void ResUNet::initialize(uint64_t seed)
{
  std::vector<Parameter*> all = stateTensors();
  const int64_t n = static_cast<int64_t>(all.size());
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
  for (int64_t i = 0; i < n; ++i) {
    Parameter& p = *all[static_cast<size_t>(i)];
    if (!p.isAllocated() || p.isExternal())
      p.allocate(); // values are overwritten: never copy mapped ones first
    float* d = p.data();
    const std::string& name = p.name();
    const auto ends = [&](const char* s) {
      const std::string suf(s);
      return name.size() >= suf.size() && name.compare(name.size() - suf.size(), suf.size(), suf) == 0;
    };
    if (ends(".kernel")) {
      // Kaiming uniform, gain sqrt(2) (ReLU), fan-in = K * Cin: bound = sqrt(6 / fan_in).
      const auto& s = p.shape();
      const int64_t fan_in = s.size() == 3 ? s[0] * s[1] : s[0];
      const double bound = std::sqrt(6.0 / static_cast<double>(std::max<int64_t>(1, fan_in)));
      uint64_t state = seed ^ (0xD1B54A32D192ED03ull * static_cast<uint64_t>(i + 1));
      for (int64_t j = 0; j < p.numel(); ++j) {
        const double u = static_cast<double>(splitMix64Next(state) >> 11) * (1.0 / 9007199254740992.0);
        d[j] = static_cast<float>((2.0 * u - 1.0) * bound);
      }
    } else if (ends(".bn.weight") || ends(".bn.running_var")) {
      std::fill(d, d + p.numel(), 1.0f);
    } else {
      std::fill(d, d + p.numel(), 0.0f);
    }
  }
}

void ResUNet::zeroGrad()
{
  for (Parameter* p : parameters())
    p->zeroGrad();
}

void ResUNet::releaseTape() { tape_.reset(); }

namespace {
void checkInput(const ResUNetConfig& c, const SparseTensor& input)
{
  if (input.isNull())
    throw std::invalid_argument("ResUNet: null input tensor");
  if (input.dimension() != c.dimension)
    throw std::invalid_argument("ResUNet: input dimension " + std::to_string(input.dimension()) +
                                ", network dimension " + std::to_string(c.dimension));
  if (input.channels() != c.in_channels)
    throw std::invalid_argument("ResUNet: input has " + std::to_string(input.channels()) +
                                " feature channels, network expects " + std::to_string(c.in_channels));
  if (input.tensorStride() != 1)
    throw std::invalid_argument("ResUNet: input must be at tensor stride 1");
}
} // namespace

SparseTensor ResUNet::forward(const SparseTensor& input, bool training)
{
  checkInput(config_, input);
  input.manager()->prepareKernelMaps(kernelMapRequests());
  tape_.reset();
  auto tape = std::make_unique<Tape>();
  const int L = config_.levels();
  tape->enc.resize(static_cast<size_t>(L));
  tape->dec.resize(static_cast<size_t>(L));
  if (input.size() == 0 && training)
    throw std::invalid_argument("ResUNet: training forward on an empty tensor");
  std::vector<SparseTensor> skip(static_cast<size_t>(L));
  SparseTensor x = input;
  for (int l = 0; l < L; ++l) {
    Level& lv = enc_[static_cast<size_t>(l)];
    Tape::LevelTape& t = tape->enc[static_cast<size_t>(l)];
    x = lv.conv->forward(x, &t.conv);
    x = lv.norm->forward(x, training, &t.norm);
    x = lv.block->forward(x, training, &t.block);
    skip[static_cast<size_t>(l)] = x;
  }
  SparseTensor d = skip[static_cast<size_t>(L - 1)];
  for (int l = L - 1; l >= 1; --l) {
    Level& lv = dec_[static_cast<size_t>(l)];
    Tape::LevelTape& t = tape->dec[static_cast<size_t>(l)];
    d = lv.conv->forward(d, &t.conv);
    d = lv.norm->forward(d, training, &t.norm);
    d = lv.block->forward(d, training, &t.block);
    d = concatenate(d, skip[static_cast<size_t>(l - 1)]);
  }
  d = relu(conv1_tr_->forward(d, &tape->conv1_tr));
  tape->conv1_tr_out = d.features();
  SparseTensor out = final_->forward(d, &tape->final);
  if (config_.normalize_output) {
    tape->pre_normalize = out.features();
    out = out.withFeatures(normalizeRows(out.features()));
  }
  tape->output_rows = out.size();
  tape_ = std::move(tape);
  return out;
}

std::vector<KernelMapRequest> ResUNet::kernelMapRequests() const
{
  std::vector<KernelMapRequest> out;
  const int L = config_.levels();
  for (int l = 0; l < L; ++l) {
    const Level& lv = enc_[static_cast<size_t>(l)];
    lv.conv->appendKernelMapRequest(l == 0 ? 1 : 1 << (l - 1), out);
    lv.block->appendKernelMapRequests(1 << l, out);
  }
  for (int l = L - 1; l >= 1; --l) {
    const Level& lv = dec_[static_cast<size_t>(l)];
    lv.conv->appendKernelMapRequest(1 << l, out);
    lv.block->appendKernelMapRequests(1 << (l - 1), out);
  }
  conv1_tr_->appendKernelMapRequest(1, out);
  final_->appendKernelMapRequest(1, out);
  return out;
}

SparseTensor ResUNet::infer(const SparseTensor& input) const
{
  checkInput(config_, input);
  input.manager()->prepareKernelMaps(kernelMapRequests());
  const int L = config_.levels();
  std::vector<SparseTensor> skip(static_cast<size_t>(L));
  SparseTensor x = input;
  for (int l = 0; l < L; ++l) {
    const Level& lv = enc_[static_cast<size_t>(l)];
    x = lv.block->forwardEval(lv.norm->forwardEval(lv.conv->forward(x)));
    skip[static_cast<size_t>(l)] = x;
  }
  SparseTensor d = skip[static_cast<size_t>(L - 1)];
  skip[static_cast<size_t>(L - 1)] = SparseTensor();
  for (int l = L - 1; l >= 1; --l) {
    const Level& lv = dec_[static_cast<size_t>(l)];
    d = lv.block->forwardEval(lv.norm->forwardEval(lv.conv->forward(d)));
    d = concatenate(d, skip[static_cast<size_t>(l - 1)]);
    skip[static_cast<size_t>(l - 1)] = SparseTensor();
  }
  d = relu(conv1_tr_->forward(d));
  SparseTensor out = final_->forward(d);
  if (config_.normalize_output)
    out = out.withFeatures(normalizeRows(out.features()));
  return out;
}

FeatureMatrix ResUNet::backward(const FeatureMatrix& grad_output)
{
  if (!tape_)
    throw std::logic_error("ResUNet::backward: no recorded forward (call forward() first)");
  Tape& tape = *tape_;
  if (grad_output.rows() != tape.output_rows || grad_output.cols() != config_.out_channels)
    throw std::invalid_argument("ResUNet::backward: gradient is " + std::to_string(grad_output.rows()) + " x " +
                                std::to_string(grad_output.cols()) + ", output is " + std::to_string(tape.output_rows) +
                                " x " + std::to_string(config_.out_channels));
  const int L = config_.levels();
  const auto& E = config_.encoder_channels;
  const auto& T = config_.decoder_channels;
  FeatureMatrix g = grad_output;
  if (config_.normalize_output)
    g = normalizeRowsBackward(g, tape.pre_normalize);
  g = final_->backward(g, tape.final);
  g = reluBackward(g, tape.conv1_tr_out);
  g = conv1_tr_->backward(g, tape.conv1_tr); // d/d [dec_1 | skip_0]
  std::vector<FeatureMatrix> gskip(static_cast<size_t>(L));
  gskip[0] = g.rightCols(E[0]);
  FeatureMatrix gd = g.leftCols(T[1]);
  for (int l = 1; l <= L - 1; ++l) {
    Level& lv = dec_[static_cast<size_t>(l)];
    Tape::LevelTape& t = tape.dec[static_cast<size_t>(l)];
    gd = lv.block->backward(gd, t.block);
    gd = lv.norm->backward(gd, t.norm);
    gd = lv.conv->backward(gd, t.conv);
    if (l == L - 1) {
      gskip[static_cast<size_t>(L - 1)] = std::move(gd);
    } else {
      // input of this transposed conv was [dec_{l+1} | skip_l]
      gskip[static_cast<size_t>(l)] = gd.rightCols(E[l]);
      FeatureMatrix next = gd.leftCols(T[l + 1]);
      gd = std::move(next);
    }
  }
  FeatureMatrix ge = std::move(gskip[static_cast<size_t>(L - 1)]);
  for (int l = L - 1; l >= 0; --l) {
    Level& lv = enc_[static_cast<size_t>(l)];
    Tape::LevelTape& t = tape.enc[static_cast<size_t>(l)];
    if (l < L - 1)
      ge += gskip[static_cast<size_t>(l)];
    ge = lv.block->backward(ge, t.block);
    ge = lv.norm->backward(ge, t.norm);
    ge = lv.conv->backward(ge, t.conv);
  }
  return ge;
}

} // namespace sparse
} // namespace pcl_dgr

#include <pcl_dgr/sparse/parameter.h>

#include <algorithm>

#ifdef _OPENMP
#include <omp.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace pcl_dgr {
namespace sparse {

int maxThreads()
{
#ifdef _OPENMP
  return std::max(1, omp_get_max_threads());
#else
  return 1;
#endif
}

bool retainFreedMemory(size_t max_retained_bytes)
{
#if defined(__GLIBC__)
  const size_t trim = std::min<size_t>(max_retained_bytes, static_cast<size_t>(INT32_MAX));
  // Fixing the thresholds disables glibc's dynamic adjustment; 32 MiB is its largest mmap threshold.
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, static_cast<int>(trim)) == 1;
#else
  (void)max_retained_bytes;
  return false;
#endif
}

Parameter::Parameter(std::string name, std::vector<int64_t> shape, bool trainable, bool allocate_now)
    : name_(std::move(name)), shape_(std::move(shape)), trainable_(trainable)
{
  numel_ = 1;
  for (int64_t d : shape_) {
    if (d < 0)
      throw std::invalid_argument("Parameter '" + name_ + "': negative dimension");
    numel_ *= d;
  }
  if (allocate_now)
    allocate();
}

void Parameter::allocate()
{
  external_ = nullptr;
  owner_.reset();
  storage_.assign(static_cast<size_t>(numel_), 0.0f);
}

void Parameter::bindExternal(const float* data, std::shared_ptr<void> owner)
{
  std::vector<float>().swap(storage_);
  external_ = data;
  owner_ = std::move(owner);
}

float* Parameter::data()
{
  if (external_) {
    std::vector<float> copy(external_, external_ + numel_);
    storage_.swap(copy);
    external_ = nullptr;
    owner_.reset();
  }
  return storage_.empty() ? nullptr : storage_.data();
}

float* Parameter::grad()
{
  if (grad_.size() != static_cast<size_t>(numel_))
    grad_.assign(static_cast<size_t>(numel_), 0.0f);
  return grad_.data();
}

void Parameter::zeroGrad()
{
  if (grad_.size() != static_cast<size_t>(numel_))
    grad_.assign(static_cast<size_t>(numel_), 0.0f);
  else
    std::fill(grad_.begin(), grad_.end(), 0.0f);
}

void Parameter::releaseGrad() { std::vector<float>().swap(grad_); }

} // namespace sparse
} // namespace pcl_dgr

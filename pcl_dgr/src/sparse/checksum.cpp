#include <pcl_dgr/sparse/checksum.h>

#include <cstring>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "pcl_dgr::sparse model files are little-endian; add byte swapping for big-endian hosts");

namespace pcl_dgr {
namespace sparse {

namespace {
constexpr uint64_t kPrime = 0x9E3779B97F4A7C15ull;
inline uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
inline uint64_t step(uint64_t h, uint64_t w) { return rotl((h ^ w) * kPrime, 29); }
inline uint64_t load64(const unsigned char* p)
{
  uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}
} // namespace

uint64_t checksum64(const void* data, size_t size, uint64_t seed)
{
  const unsigned char* p = static_cast<const unsigned char*>(data);
  uint64_t h0 = seed ^ 0x243F6A8885A308D3ull, h1 = seed ^ 0x13198A2E03707344ull;
  uint64_t h2 = seed ^ 0xA4093822299F31D0ull, h3 = seed ^ 0x082EFA98EC4E6C89ull;
  size_t i = 0;
  for (; i + 32 <= size; i += 32) {
    h0 = step(h0, load64(p + i));
    h1 = step(h1, load64(p + i + 8));
    h2 = step(h2, load64(p + i + 16));
    h3 = step(h3, load64(p + i + 24));
  }
  if (i < size) {
    unsigned char tail[32] = {0};
    std::memcpy(tail, p + i, size - i);
    h0 = step(h0, load64(tail));
    h1 = step(h1, load64(tail + 8));
    h2 = step(h2, load64(tail + 16));
    h3 = step(h3, load64(tail + 24));
  }
  uint64_t r = (static_cast<uint64_t>(size) * kPrime) ^ seed;
  r = step(r, h0);
  r = step(r, h1);
  r = step(r, h2);
  r = step(r, h3);
  r ^= r >> 33;
  r *= 0xFF51AFD7ED558CCDull;
  r ^= r >> 33;
  return r;
}

} // namespace sparse
} // namespace pcl_dgr

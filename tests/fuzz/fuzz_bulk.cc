// libFuzzer target: shared-memory bulk descriptors and segments (transport/shm_ring.h). A ring is written
// with a real payload; each input is a descriptor (slot, generation, size, CRC, instance, which segment
// name) and optionally bytes that overwrite the start of the segment, as a broken or hostile process with
// access to /dev/shm could. ShmRingReader::read must refuse anything that does not name a complete,
// current, intact payload, without reading outside the segment.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/mman.h>
#include <unistd.h>
#include <vector>

#include "scrollgrid/transport/shm_ring.h"

using namespace scrollgrid::transport;

namespace {

constexpr std::uint32_t kSlots = 4;
constexpr std::uint64_t kSlotBytes = 4096;

struct Ring {
  std::string name = "/scrollgrid.fuzz." + std::to_string(getpid());
  ShmRingWriter writer = ShmRingWriter::create(name, kSlots, kSlotBytes).value();
  BulkDescriptor valid;
  Ring() {
    std::vector<std::uint8_t> payload(1000);
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 7);
    valid = writer.write(payload).value();
  }
};

Ring& ring() {
  static Ring r;
  return r;
}

template <class T>
T take(const std::uint8_t*& data, std::size_t& size) {
  T v{};
  const std::size_t n = std::min(size, sizeof(T));
  std::memcpy(&v, data, n);
  data += n;
  size -= n;
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Ring& r = ring();
  BulkDescriptor d = r.valid;
  const std::uint8_t which = take<std::uint8_t>(data, size);
  d.slot = r.valid.slot ^ take<std::uint32_t>(data, size);
  d.generation = r.valid.generation ^ take<std::uint64_t>(data, size);
  d.size_bytes = r.valid.size_bytes ^ take<std::uint64_t>(data, size);
  d.crc32c = r.valid.crc32c ^ take<std::uint32_t>(data, size);
  d.instance = r.valid.instance ^ (which & 1 ? take<std::uint64_t>(data, size) : 0);
  if (which & 2) d.segment = "/scrollgrid.fuzz.missing";
  if (which & 4)
    d.segment = std::string(reinterpret_cast<const char*>(data), std::min<std::size_t>(size, 40));
  // The rest overwrites the segment's first bytes (its header, then slot headers), then is restored.
  std::vector<std::uint8_t> saved;
  void* base = nullptr;
  std::size_t mapped = 0;
  if (which & 8 && size > 0) {
    const int fd = shm_open(r.name.c_str(), O_RDWR, 0);
    if (fd >= 0) {
      mapped = std::min<std::size_t>(size, 4096);
      base = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
      close(fd);
      if (base == MAP_FAILED) {
        base = nullptr;
      } else {
        saved.assign(static_cast<std::uint8_t*>(base), static_cast<std::uint8_t*>(base) + mapped);
        std::memcpy(base, data, mapped);
      }
    }
  }
  ShmRingReader reader;
  std::vector<std::uint8_t> out;
  if (reader.read(d, &out).isOk() && out.size() != d.size_bytes) __builtin_trap();
  if (base != nullptr) {
    std::memcpy(base, saved.data(), mapped);
    munmap(base, mapped);
  }
  return 0;
}

#include "scrollgrid/transport/shm_ring.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>

#include "scrollgrid/transport/dds.h"

namespace scrollgrid::transport {
namespace {

constexpr std::uint64_t kMagic = 0x5347524e47303031ull;  // "SGRNG001"
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kMaxSlots = 1024;
constexpr std::uint64_t kMaxSlotBytes = 1ull << 30;

struct alignas(64) RingHeader {
  std::uint64_t magic;
  std::uint32_t version;
  std::uint32_t slots;
  std::uint64_t slot_bytes;  // a multiple of 64
  std::uint64_t instance;    // set when the segment is (re)initialised
  std::atomic<std::uint64_t> next;
};

struct alignas(64) SlotHeader {
  std::atomic<std::uint64_t> generation;  // odd while being written
  std::uint64_t size;
  std::uint32_t crc;
};

static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the ring needs lock-free 64-bit atomics");

std::uint64_t roundUp64(std::uint64_t n) { return (n + 63) & ~std::uint64_t{63}; }

std::size_t segmentBytes(std::uint32_t slots, std::uint64_t slot_bytes) {
  return sizeof(RingHeader) + static_cast<std::size_t>(slots) * (sizeof(SlotHeader) + slot_bytes);
}

SlotHeader* slotHeader(void* base, std::uint32_t slot) {
  return reinterpret_cast<SlotHeader*>(static_cast<char*>(base) + sizeof(RingHeader)) + slot;
}

std::uint8_t* slotData(void* base, std::uint32_t slots, std::uint64_t slot_bytes, std::uint32_t slot) {
  return reinterpret_cast<std::uint8_t*>(static_cast<char*>(base) + sizeof(RingHeader) +
                                         slots * sizeof(SlotHeader)) +
         slot * slot_bytes;
}

Status errnoStatus(const std::string& what) { return Status::invalid(what + ": " + std::strerror(errno)); }

Status validName(const std::string& name) {
  if (name.size() < 2 || name.size() > 200 || name[0] != '/' || name.find('/', 1) != std::string::npos) {
    return Status::invalid("shm: segment name must be '/' and 1-199 characters without '/', got '" + name +
                           "'");
  }
  return Status::ok();
}

const std::array<std::uint32_t, 256>& crcTable() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0x82F63B78u ^ (c >> 1) : c >> 1;  // Castagnoli, reflected
      t[i] = c;
    }
    return t;
  }();
  return table;
}

}  // namespace

namespace {

std::uint32_t crc32cTable(std::span<const std::uint8_t> data) {
  const auto& t = crcTable();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : data) c = t[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

#if defined(__x86_64__)
// SSE 4.2 has CRC-32C in hardware, 8 bytes per instruction (a 1.5 MB payload in ~0.2 ms).
__attribute__((target("sse4.2"))) std::uint32_t crc32cSse42(std::span<const std::uint8_t> data) {
  std::uint64_t c = 0xFFFFFFFFu;
  std::size_t i = 0;
  for (; i + 8 <= data.size(); i += 8) {
    std::uint64_t word;
    std::memcpy(&word, data.data() + i, 8);
    c = __builtin_ia32_crc32di(c, word);
  }
  std::uint32_t c32 = static_cast<std::uint32_t>(c);
  for (; i < data.size(); ++i) c32 = __builtin_ia32_crc32qi(c32, data[i]);
  return c32 ^ 0xFFFFFFFFu;
}
#endif

}  // namespace

std::uint32_t crc32c(std::span<const std::uint8_t> data) {
#if defined(__x86_64__)
  static const bool hardware = __builtin_cpu_supports("sse4.2");
  if (hardware) return crc32cSse42(data);
#endif
  return crc32cTable(data);
}

// --- writer ---

Result<ShmRingWriter> ShmRingWriter::create(const std::string& name, std::uint32_t slots,
                                            std::uint64_t slot_bytes) {
  if (Status s = validName(name); !s) return s;
  if (slots < 2 || slots > kMaxSlots) return Status::invalid("shm: slots must be in [2, 1024]");
  if (slot_bytes == 0 || slot_bytes > kMaxSlotBytes)
    return Status::invalid("shm: slot size must be in (0, 1 GiB]");
  const std::uint64_t stride = roundUp64(slot_bytes);
  const std::size_t bytes = segmentBytes(slots, stride);

  const int fd = shm_open(name.c_str(), O_RDWR | O_CREAT, 0600);
  if (fd < 0) return errnoStatus("shm: open " + name);
  struct stat st {};
  bool reuse = fstat(fd, &st) == 0 && static_cast<std::size_t>(st.st_size) == bytes;
  if (!reuse && ftruncate(fd, static_cast<off_t>(bytes)) != 0) {
    const Status s = errnoStatus("shm: size " + name);
    close(fd);
    return s;
  }
  void* base = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
  close(fd);
  if (base == MAP_FAILED) return errnoStatus("shm: map " + name);
  auto* h = static_cast<RingHeader*>(base);
  // A segment left by a killed writer with the same geometry keeps its generations, so readers holding
  // descriptors of it notice overwrites; anything else is initialised afresh.
  reuse =
      reuse && h->magic == kMagic && h->version == kVersion && h->slots == slots && h->slot_bytes == stride;
  if (!reuse) {
    std::memset(base, 0, sizeof(RingHeader) + slots * sizeof(SlotHeader));
    h->version = kVersion;
    h->slots = slots;
    h->slot_bytes = stride;
    h->instance = static_cast<std::uint64_t>(nowNs());
    h->next.store(0);
    std::atomic_thread_fence(std::memory_order_release);
    h->magic = kMagic;
  } else {
    for (std::uint32_t i = 0; i < slots; ++i) {  // a write cut short by the kill: mark it complete-invalid
      SlotHeader* sh = slotHeader(base, i);
      const std::uint64_t g = sh->generation.load();
      if (g & 1) sh->generation.store(g + 1);
    }
  }
  ShmRingWriter w;
  w.name_ = name;
  w.base_ = base;
  w.mapped_bytes_ = bytes;
  w.slots_ = slots;
  w.slot_bytes_ = stride;
  w.max_payload_ = slot_bytes;
  return w;
}

ShmRingWriter::ShmRingWriter(ShmRingWriter&& o) noexcept
    : name_(std::move(o.name_)),
      base_(std::exchange(o.base_, nullptr)),
      mapped_bytes_(o.mapped_bytes_),
      slots_(o.slots_),
      slot_bytes_(o.slot_bytes_),
      max_payload_(o.max_payload_),
      unlink_(o.unlink_) {}

ShmRingWriter& ShmRingWriter::operator=(ShmRingWriter&& o) noexcept {
  if (this != &o) {
    release();
    name_ = std::move(o.name_);
    base_ = std::exchange(o.base_, nullptr);
    mapped_bytes_ = o.mapped_bytes_;
    slots_ = o.slots_;
    slot_bytes_ = o.slot_bytes_;
    max_payload_ = o.max_payload_;
    unlink_ = o.unlink_;
  }
  return *this;
}

ShmRingWriter::~ShmRingWriter() { release(); }

void ShmRingWriter::release() {
  if (base_ == nullptr) return;
  munmap(base_, mapped_bytes_);
  base_ = nullptr;
  if (unlink_) shm_unlink(name_.c_str());
}

Result<BulkDescriptor> ShmRingWriter::write(std::span<const std::uint8_t> payload) {
  if (base_ == nullptr) return Status::invalid("shm: writer is closed");
  if (payload.size() > max_payload_) {
    return Status::invalid("shm: payload of " + std::to_string(payload.size()) +
                           " bytes over the slot size " + std::to_string(max_payload_) + " of " + name_);
  }
  auto* h = static_cast<RingHeader*>(base_);
  const std::uint32_t slot = static_cast<std::uint32_t>(h->next.fetch_add(1) % slots_);
  SlotHeader* sh = slotHeader(base_, slot);
  const std::uint64_t g = sh->generation.load(std::memory_order_relaxed);
  sh->generation.store(g + 1, std::memory_order_relaxed);  // odd: being written
  std::atomic_thread_fence(std::memory_order_release);
  if (!payload.empty())
    std::memcpy(slotData(base_, slots_, slot_bytes_, slot), payload.data(), payload.size());
  sh->size = payload.size();
  sh->crc = crc32c(payload);
  sh->generation.store(g + 2, std::memory_order_release);
  return BulkDescriptor{name_, h->instance, slot, g + 2, payload.size(), sh->crc};
}

// --- reader ---

ShmRingReader::ShmRingReader(ShmRingReader&& o) noexcept
    : name_(std::move(o.name_)),
      base_(std::exchange(o.base_, nullptr)),
      mapped_bytes_(o.mapped_bytes_),
      instance_(o.instance_) {}

ShmRingReader& ShmRingReader::operator=(ShmRingReader&& o) noexcept {
  if (this != &o) {
    release();
    name_ = std::move(o.name_);
    base_ = std::exchange(o.base_, nullptr);
    mapped_bytes_ = o.mapped_bytes_;
    instance_ = o.instance_;
  }
  return *this;
}

ShmRingReader::~ShmRingReader() { release(); }

void ShmRingReader::release() {
  if (base_ != nullptr) munmap(base_, mapped_bytes_);
  base_ = nullptr;
  name_.clear();
}

Status ShmRingReader::open(const std::string& name) {
  release();
  if (Status s = validName(name); !s) return s;
  const int fd = shm_open(name.c_str(), O_RDONLY, 0);
  if (fd < 0) return errnoStatus("shm: open " + name);
  struct stat st {};
  if (fstat(fd, &st) != 0 || static_cast<std::size_t>(st.st_size) < sizeof(RingHeader)) {
    close(fd);
    return Status::invalid("shm: " + name + " is too small to be a ring");
  }
  void* base =
      mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_SHARED | MAP_POPULATE, fd, 0);
  close(fd);
  if (base == MAP_FAILED) return errnoStatus("shm: map " + name);
  const auto* h = static_cast<const RingHeader*>(base);
  const bool valid = h->magic == kMagic && h->version == kVersion && h->slots >= 2 && h->slots <= kMaxSlots &&
                     h->slot_bytes > 0 && h->slot_bytes <= kMaxSlotBytes && h->slot_bytes % 64 == 0 &&
                     segmentBytes(h->slots, h->slot_bytes) == static_cast<std::size_t>(st.st_size);
  if (!valid) {
    munmap(base, static_cast<std::size_t>(st.st_size));
    return Status::invalid("shm: " + name + " is not a ring of this version");
  }
  name_ = name;
  base_ = base;
  mapped_bytes_ = static_cast<std::size_t>(st.st_size);
  instance_ = h->instance;
  return Status::ok();
}

Status ShmRingReader::read(const BulkDescriptor& d, std::vector<std::uint8_t>* out) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    // The second attempt reopens: the writer may have recreated the segment since it was mapped.
    if (base_ == nullptr || name_ != d.segment || instance_ != d.instance || attempt == 1) {
      if (Status s = open(d.segment); !s) return s;
    }
    const auto* h = static_cast<const RingHeader*>(base_);
    if (h->instance != d.instance) {
      if (attempt == 0) continue;
      return Status::invalid("shm: " + d.segment + " was recreated since the descriptor was written");
    }
    if (d.slot >= h->slots || d.size_bytes > h->slot_bytes) {
      return Status::invalid("shm: descriptor outside " + d.segment + " (slot " + std::to_string(d.slot) +
                             ", " + std::to_string(d.size_bytes) + " bytes)");
    }
    if (d.generation == 0 || (d.generation & 1))
      return Status::invalid("shm: descriptor with an invalid generation");
    const SlotHeader* sh = slotHeader(base_, d.slot);
    if (sh->generation.load(std::memory_order_acquire) != d.generation) {
      if (attempt == 0) continue;
      return Status::invalid("shm: slot " + std::to_string(d.slot) + " of " + d.segment +
                             " was overwritten before it was read");
    }
    const std::uint8_t* src = slotData(base_, h->slots, h->slot_bytes, d.slot);
    std::vector<std::uint8_t> copy(src, src + d.size_bytes);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (sh->generation.load(std::memory_order_relaxed) != d.generation) {
      return Status::invalid("shm: slot " + std::to_string(d.slot) + " of " + d.segment +
                             " was overwritten while being read");
    }
    if (crc32c(copy) != d.crc32c) return Status::invalid("shm: CRC mismatch in " + d.segment);
    *out = std::move(copy);
    return Status::ok();
  }
  return Status::invalid("shm: unreadable descriptor");
}

}  // namespace scrollgrid::transport

#pragma once
// Bulk data between processes on one host: a POSIX shared-memory ring of fixed-size slots, written by one
// process and read by any number, with a small descriptor (msg::BulkRef: segment and its incarnation, slot,
// generation, size, CRC-32C) sent over DDS (docs/MESSAGES.md, "Shared memory", says why this and not
// iceoryx).
//
// Each slot has a generation counter, odd while the writer fills it (a seqlock): a reader copies the
// payload out and accepts it only if the generation is the descriptor's before and after the copy and
// the CRC matches, so a slot overwritten meanwhile (the reader too slow for the ring) is reported, never
// returned torn. A restarted writer reopens its segment with the same geometry and continues the
// generations; a reader reopens the segment when the writer recreated it. The writer unlinks the segment
// on destruction (clean shutdown); a killed writer's segment is reused by its successor.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"

namespace scrollgrid::transport {

struct BulkDescriptor {
  std::string segment;
  std::uint64_t instance = 0;  // which incarnation of the segment (set when it was initialised)
  std::uint32_t slot = 0;
  std::uint64_t generation = 0;
  std::uint64_t size_bytes = 0;
  std::uint32_t crc32c = 0;
};

std::uint32_t crc32c(std::span<const std::uint8_t> data);

class ShmRingWriter {
 public:
  // name: a POSIX shm name ("/scrollgrid.<domain>.<topic>"); slots >= 2; slot_bytes: the largest payload.
  static Result<ShmRingWriter> create(const std::string& name, std::uint32_t slots, std::uint64_t slot_bytes);
  ShmRingWriter(ShmRingWriter&& other) noexcept;
  ShmRingWriter& operator=(ShmRingWriter&& other) noexcept;
  ShmRingWriter(const ShmRingWriter&) = delete;
  ShmRingWriter& operator=(const ShmRingWriter&) = delete;
  ~ShmRingWriter();  // unmaps and unlinks

  // Copies payload into the next slot; the descriptor to publish.
  Result<BulkDescriptor> write(std::span<const std::uint8_t> payload);
  const std::string& name() const { return name_; }
  std::uint64_t slotBytes() const { return slot_bytes_; }

 private:
  ShmRingWriter() = default;
  void release();

  std::string name_;
  void* base_ = nullptr;
  std::size_t mapped_bytes_ = 0;
  std::uint32_t slots_ = 0;
  std::uint64_t slot_bytes_ = 0;   // stride, a multiple of 64
  std::uint64_t max_payload_ = 0;  // as asked for
  bool unlink_ = true;
};

class ShmRingReader {
 public:
  ShmRingReader() = default;
  ShmRingReader(ShmRingReader&& other) noexcept;
  ShmRingReader& operator=(ShmRingReader&& other) noexcept;
  ShmRingReader(const ShmRingReader&) = delete;
  ShmRingReader& operator=(const ShmRingReader&) = delete;
  ~ShmRingReader();

  // Copies the payload a descriptor names into out. Errors (and out untouched) when the segment is
  // missing or malformed, the descriptor points outside it, the slot was overwritten, or the CRC fails.
  Status read(const BulkDescriptor& descriptor, std::vector<std::uint8_t>* out);

 private:
  Status open(const std::string& name);
  void release();

  std::string name_;
  void* base_ = nullptr;
  std::size_t mapped_bytes_ = 0;
  std::uint64_t instance_ = 0;  // the segment's creation id, to notice a recreated segment
};

}  // namespace scrollgrid::transport

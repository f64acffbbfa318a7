// emulators/sick_emulators.hpp: an emulated SICK LMS2xx on a pseudo-terminal and an emulated
// CoLa A/B scanner (LMS1xx/TiM-like) on a loopback TCP port, with fault injection.
//
// Both run one thread each (start() / stop()); the fault and statistics members are atomics
// that the test thread sets and reads while the emulator runs.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "emulators/scan_source.hpp"
#include "hal/status.hpp"

namespace poleslam::emulators {

/// Faults applied to what the emulated device sends (each counter is consumed as it is used).
struct SickFaults {
  std::atomic<uint32_t> torn{0};          ///< next N telegrams written in small pieces (1..200 B)
  std::atomic<uint32_t> bad_checksum{0};  ///< next N scan telegrams with a wrong CRC / XOR
  std::atomic<uint32_t> garbage{0};       ///< next N telegrams preceded by 1..64 junk bytes
  std::atomic<uint32_t> silence_ms{0};    ///< stop sending scans for this long (then resume)
  std::atomic<uint32_t> skip_scans{0};    ///< CoLa: advance the scan counter by N extra (drops)
  std::atomic<bool> disconnect{false};    ///< drop the line now (pty recreated / socket closed)
};

struct SickEmulatorStats {
  std::atomic<uint64_t> scans_sent{0};
  std::atomic<uint64_t> commands{0};             ///< well-formed host commands
  std::atomic<uint64_t> bad_commands{0};         ///< rejected / unknown host telegrams
  std::atomic<uint64_t> disconnects{0};          ///< faults.disconnect served
  std::atomic<uint64_t> connections{0};          ///< TCP accepts / pty (re)creations
  std::atomic<uint64_t> baud_mismatch_bytes{0};  ///< LMS2xx: bytes read at the wrong line speed
  std::atomic<uint32_t> baud{9600};              ///< LMS2xx emulated line speed
};

/// The thread and the fault/statistics members both emulators share.
class SickEmulatorBase {
 public:
  SickEmulatorBase(const SickEmulatorBase&) = delete;
  SickEmulatorBase& operator=(const SickEmulatorBase&) = delete;
  SickFaults faults;
  SickEmulatorStats stats;

 protected:
  explicit SickEmulatorBase(ScanSource& source) : source_(source) {}
  ~SickEmulatorBase() = default;  // the emulator's destructor stops the thread first
  /// Runs `body` on the emulator thread; it loops while running_.
  template <class Body>
  void start_thread(Body body) {
    running_ = true;
    thread_ = std::thread(body);
  }
  /// Ends the thread and waits for it. @return false if it was not running.
  bool stop_thread() {
    if (!running_.exchange(false)) return false;
    if (thread_.joinable()) thread_.join();
    return true;
  }

  ScanSource& source_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

class Lms2xxEmulator : public SickEmulatorBase {
 public:
  struct Options {
    /// Symlink (replaced atomically) that always points at the current pty slave; the driver
    /// opens this path, so a "disconnect" (new pty) is found again by reopening it.
    std::string link_path;
    uint32_t scan_period_us = 26667;  ///< 37.5 Hz (0.5 deg); the line limits it anyway
    bool check_line_speed = true;     ///< ignore input / send nothing while the pty's termios
                                      ///< speed differs from the emulated device speed
  };
  Lms2xxEmulator(ScanSource& source, Options opt);
  ~Lms2xxEmulator();
  /// Creates the pty and the link, starts the thread. @return kOk or the pty error.
  hal::Status start();
  void stop();
  const std::string& device_path() const { return opt_.link_path; }

 private:
  void run();
  struct Impl;
  Impl* impl_ = nullptr;
  Options opt_;
};

class ColaEmulator : public SickEmulatorBase {
 public:
  enum class Variant : uint8_t { kAuto, kA, kB };  ///< kAuto: answer in the client's variant
  struct Options {
    Variant variant = Variant::kAuto;
    uint32_t scan_period_us = 20000;           ///< 50 Hz (LMS111)
    uint32_t device_clock_start_us = 1000000;  ///< first TimeSinceStartup (set near 2^32
                                               ///< to exercise the 71.6-min wrap)
    uint32_t password_hash = 0xF4724744u;      ///< accepted for SetAccessMode
  };
  ColaEmulator(ScanSource& source, Options opt);
  ~ColaEmulator();
  /// Listens on 127.0.0.1, an ephemeral port. @return kOk or kIoError.
  hal::Status start();
  void stop();
  uint16_t port() const { return port_; }

 private:
  void run();
  struct Impl;
  Impl* impl_ = nullptr;
  Options opt_;
  uint16_t port_ = 0;
};

/// Encodes a ScanFrame as an LMDscandata payload (no frame), as the emulator sends it:
/// DIST1 (mm, scale 1) and, when the frame has RSSI, RSSI1 (16 bit); name block
/// "PoleSLAM emulator". @return payload bytes, 0 if cap is too small.
struct LmdCounters {
  uint16_t telegram_counter = 0;
  uint16_t scan_counter = 0;
  uint32_t time_since_startup_us = 0;
  uint32_t time_of_transmission_us = 0;
  uint32_t scan_frequency = 5000;  ///< 1/100 Hz
};
size_t encode_lmdscandata_payload(bool ascii, const char* command_type, const hal::ScanFrame& f,
                                  const LmdCounters& c, uint8_t* out, size_t cap);
/// Encodes a ScanFrame as LMS2xx 0xB0 DATA (mm unit, reflector in bit 13). @return bytes.
size_t encode_lms2xx_scan_data(const hal::ScanFrame& f, uint8_t* out, size_t cap);

}  // namespace poleslam::emulators

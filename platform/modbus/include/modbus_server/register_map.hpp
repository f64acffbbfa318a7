// modbus_server/register_map.hpp: the Modbus TCP register map of the pose server (docs/modbus.md)
// and the pure functions that encode it and check requests against it.
//
// Nothing here touches a socket or a thread: the server (pose_server.hpp) and the tests call these
// functions on plain arrays. Addresses are PDU addresses (0-based, mbpoll -0); a PLC that counts
// from 1 (3x0001 / 4x0001 notation) adds one.
//
// 32-bit values (float32, int32, uint32) occupy two consecutive registers. Bytes A B C D are the
// value's big-endian bytes (A = most significant); each register travels high byte first, as
// Modbus requires. WordOrder says which bytes go into the first and second register:
//   kABCD: reg0 = A B, reg1 = C D   (Modbus "big endian", the default; mbpoll -B)
//   kCDAB: reg0 = C D, reg1 = A B   (word swap; mbpoll without -B, many PLCs' default)
//   kBADC: reg0 = B A, reg1 = D C   (byte swap inside each word)
//   kDCBA: reg0 = D C, reg1 = B A   (fully little endian)
// The test pattern (input registers 0-1 = 123456.0f = 0x47F12000) lets an integrator see which
// order the client expects: in kABCD it reads 0x47F1 0x2000.
#pragma once

#include <cstddef>
#include <cstdint>

namespace poleslam::platform::modbus {

enum class WordOrder : uint8_t { kABCD = 0, kCDAB, kBADC, kDCBA };

/// "ABCD", "CDAB", "BADC" or "DCBA" (case-insensitive). @return false (out untouched) otherwise.
bool parse_word_order(const char* text, WordOrder* out);
const char* to_string(WordOrder order);

/// Pack/unpack a 32-bit pattern into/from two registers in `order`. Floats are packed from their
/// IEEE-754 bits (memcpy), never through libmodbus' modbus_set_float*() helpers, whose word order
/// in Debian 12's 3.1.6 does not match their names.
void pack_u32(uint32_t value, WordOrder order, uint16_t out[2]);
uint32_t unpack_u32(const uint16_t in[2], WordOrder order);
void pack_f32(float value, WordOrder order, uint16_t out[2]);
float unpack_f32(const uint16_t in[2], WordOrder order);
void pack_i32(int32_t value, WordOrder order, uint16_t out[2]);
int32_t unpack_i32(const uint16_t in[2], WordOrder order);

/// Converts metres / radians to the int32 milli-units of the map: rounded to nearest,
/// saturated to [INT32_MIN + 1, INT32_MAX]; NaN or infinity gives kInvalidInt32.
constexpr int32_t kInvalidInt32 = INT32_MIN;
int32_t to_milli_i32(double value);

constexpr float kTestPatternF32 = 123456.0f;   ///< bits 0x47F12000
constexpr uint32_t kTestPatternU32 = 123456u;  ///< 0x0001E240
constexpr uint16_t kRegisterMapVersion = 1;

/// Input registers (function 0x04), PDU addresses.
namespace ir {
constexpr uint16_t kTestPatternF32 = 0;   ///< 2 regs, float32 123456.0
constexpr uint16_t kTestPatternU32 = 2;   ///< 2 regs, uint32 123456
constexpr uint16_t kMapVersion = 4;       ///< uint16
constexpr uint16_t kHeartbeat = 5;        ///< uint16, +1 per publish, wraps
constexpr uint16_t kStatus = 6;           ///< uint16 bit field, see status_bits
constexpr uint16_t kMode = 7;             ///< uint16, FilterMode
constexpr uint16_t kXF32 = 8;             ///< float32 m
constexpr uint16_t kYF32 = 10;            ///< float32 m
constexpr uint16_t kThetaF32 = 12;        ///< float32 rad, (-pi, pi]
constexpr uint16_t kXMm = 14;             ///< int32 mm
constexpr uint16_t kYMm = 16;             ///< int32 mm
constexpr uint16_t kThetaMrad = 18;       ///< int32 mrad
constexpr uint16_t kVarX = 20;            ///< float32 m^2
constexpr uint16_t kVarY = 22;            ///< float32 m^2
constexpr uint16_t kVarTheta = 24;        ///< float32 rad^2
constexpr uint16_t kNeff = 26;            ///< float32 (particles)
constexpr uint16_t kLandmarkCount = 28;   ///< uint16
constexpr uint16_t kClients = 29;         ///< uint16, clients connected now
constexpr uint16_t kStampMs = 30;         ///< uint32, estimate stamp in ms (caller's clock, wraps)
constexpr uint16_t kAgeMs = 32;           ///< uint16, ms since the last publish (saturates)
constexpr uint16_t kCmdAcceptedSeq = 33;  ///< uint16, seq of the last command queued
constexpr uint16_t kCmdDoneSeq = 34;      ///< uint16, seq of the last command the estimator ran
constexpr uint16_t kCmdResult = 35;       ///< uint16, CommandResult of that command
constexpr uint16_t kClientsDropped = 36;  ///< uint16, clients dropped for errors (wraps)
constexpr uint16_t kExceptions = 37;      ///< uint16, exception replies sent (wraps)
constexpr uint16_t kCount = 38;
}  // namespace ir

/// Holding registers (functions 0x03, 0x06, 0x10, 0x17), PDU addresses.
namespace hr {
constexpr uint16_t kCommand = 0;        ///< write a CommandCode; reads back the last one accepted
constexpr uint16_t kResetXF32 = 1;      ///< float32 m, argument of kResetAtPose
constexpr uint16_t kResetYF32 = 3;      ///< float32 m
constexpr uint16_t kResetThetaF32 = 5;  ///< float32 rad
constexpr uint16_t kCount = 7;
}  // namespace hr

enum class CommandCode : uint16_t {
  kNone = 0,                ///< accepted and ignored (lets a PLC clear the register)
  kResetFilter = 1,         ///< restart the filter at its configured initial pose, empty map
  kSaveMap = 2,             ///< save the current map
  kLocaliseOnSavedMap = 3,  ///< switch to localisation on the saved map
  kResetAtPose = 4,         ///< restart at the pose in hr::kResetXF32..kResetThetaF32
};
constexpr uint16_t kMaxCommandCode = 4;
const char* to_string(CommandCode code);

/// What the estimator loop reports back for the last command it ran (ir::kCmdResult).
enum class CommandResult : uint16_t {
  kNone = 0,  ///< no command has run yet
  kOk = 1,
  kFailed = 2,       ///< tried and failed (e.g. no saved map to localise on)
  kUnsupported = 3,  ///< this build / mode cannot do it
};

/// ir::kMode.
enum class FilterMode : uint16_t {
  kNotInitialised = 0,
  kSlam = 1,           ///< mapping and localising
  kLocalisation = 2,   ///< localising on a fixed (saved) map
  kDeadReckoning = 3,  ///< wheel odometry only (no filter)
  kFault = 4,
};

/// ir::kStatus bits. Bits 0-13 come from the publisher (PoseSnapshot::status_bits); bits 14-15 are
/// set by the server itself and override whatever the publisher put there.
namespace status_bits {
constexpr uint16_t kPoseValid = 1u << 0;     ///< the pose is meaningful
constexpr uint16_t kFilterOk = 1u << 1;      ///< the last filter step returned ok
constexpr uint16_t kNeffLow = 1u << 2;       ///< Neff below the resampling threshold
constexpr uint16_t kEncodersOk = 1u << 3;    ///< wheel encoders healthy (no stale wheel, no fault)
constexpr uint16_t kScannerOk = 1u << 4;     ///< LIDAR healthy
constexpr uint16_t kEncoderFault = 1u << 5;  ///< encoder fault counted since the last publish
constexpr uint16_t kScannerFault = 1u << 6;  ///< scanner fault counted since the last publish
constexpr uint16_t kMapFull = 1u << 7;       ///< landmark capacity reached
constexpr uint16_t kMapSaved = 1u << 8;      ///< a saved map is available for localisation
/// The estimate no longer explains what the scanner sees (estimator/track_monitor.hpp).
constexpr uint16_t kTrackDegraded = 1u << 9;
constexpr uint16_t kSimulated = 1u << 13;  ///< data comes from the simulator, not a robot
constexpr uint16_t kPublisherMask = 0x3FFFu;
constexpr uint16_t kStale = 1u << 14;           ///< server: no publish within stale_after_ms
constexpr uint16_t kNeverPublished = 1u << 15;  ///< server: nothing published yet
}  // namespace status_bits

/// What the estimator thread hands to the server (PoseServer::publish). Plain and trivially
/// copyable. Units as named; the covariance is the diagonal of the (x, y, theta) covariance.
struct PoseSnapshot {
  uint64_t stamp_us = 0;  ///< estimate time on the publisher's monotonic clock
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;  ///< wrapped to (-pi, pi] by the publisher
  double var_x_m2 = 0.0;
  double var_y_m2 = 0.0;
  double var_theta_rad2 = 0.0;
  double neff = 0.0;
  uint32_t landmark_count = 0;  ///< saturated to 65535 on the wire
  FilterMode mode = FilterMode::kNotInitialised;
  uint16_t status_bits = 0;   ///< status_bits::k* (bits 0-13)
  uint16_t cmd_done_seq = 0;  ///< Command::seq of the last command the estimator ran
  CommandResult cmd_result = CommandResult::kNone;
};

/// Values the server thread owns and adds at reply time.
struct ServerFields {
  uint16_t heartbeat = 0;
  uint16_t clients = 0;
  uint16_t age_ms = 0;
  uint16_t cmd_accepted_seq = 0;
  uint16_t clients_dropped = 0;
  uint16_t exceptions = 0;
  bool stale = false;
  bool never_published = false;
};

/// Fills all ir::kCount input registers. Pure; `regs` must hold ir::kCount values.
void encode_input_registers(const PoseSnapshot& snap, const ServerFields& server, WordOrder order,
                            uint16_t* regs);

/// Outcome of checking one complete Modbus TCP ADU against the map before it is answered.
struct RequestCheck {
  uint8_t function = 0;
  /// 0: answer normally (modbus_reply). Otherwise the Modbus exception code to reply with:
  /// 1 illegal function, 2 illegal data address, 3 illegal data value, 6 server busy (never set
  /// here; the server uses it when its command queue is full).
  uint8_t exception = 0;
  bool writes_command = false;  ///< the request writes hr::kCommand ...
  uint16_t command_value = 0;   ///< ... with this value (valid when writes_command)
  /// Holding registers a valid write request sets: [write_addr, write_addr + write_qty), values
  /// big-endian from adu[write_values_offset]. write_qty is 0 for reads and refused requests.
  uint16_t write_addr = 0;
  uint16_t write_qty = 0;
  size_t write_values_offset = 0;
};

/// Applies the write described by `check` (from check_request on the same `adu`) to `regs`
/// (hr::kCount holding registers). Lets the server build a command's arguments before it replies.
void apply_write(const RequestCheck& check, const uint8_t* adu, uint16_t* regs);

/// Checks function code, PDU length, quantities, address ranges and command values, in the order
/// the Modbus application protocol specifies (function, quantity, address, value).
/// `adu` is a whole frame: 7-byte MBAP header then the PDU; `len` >= 8 (the framer guarantees it).
/// Supported: 0x03, 0x04, 0x06, 0x10, 0x17. Everything else is an illegal function (no coils or
/// discrete inputs are mapped).
RequestCheck check_request(const uint8_t* adu, size_t len);

/// MBAP header: transaction id (2), protocol id (2, must be 0), length (2, counts unit id + PDU),
/// unit id (1). A length outside [2, 254] or a non-zero protocol id is not Modbus: the server
/// drops the connection (there is no way to reply to a frame it cannot delimit).
constexpr size_t kMbapHeaderLength = 7;
constexpr size_t kMaxAduLength = 260;
enum class FrameStatus : uint8_t { kNeedMore, kComplete, kBadHeader };
/// Looks at the first `len` buffered bytes. kComplete sets *frame_len to the ADU length.
FrameStatus frame_length(const uint8_t* buf, size_t len, size_t* frame_len);

}  // namespace poleslam::platform::modbus

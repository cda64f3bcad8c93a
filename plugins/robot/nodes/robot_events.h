// The robot plugin's event messages: what its nodes decided and what happened, as typed fields
// that plots and code read directly (no JSON inside a message, no text to search). Every event
// also carries a text for people (`reason` or `message`); no code parses it.
//
//   robot.PlannerEvent     robot/MotionPlanner.events     started, stopped, target accepted /
//                                                          refused / late, update refused late,
//                                                          stroke done, robot holding
//   robot.InterfaceEvent   robot/KukaRsi.events, robot/KukaEki.events
//                                                          the RSI client's log (refusals with the
//                                                          guard's verdict and numbers, holds, late
//                                                          replies, ...), the controller going silent;
//                                                          EKI commands sent, refusals, returns
//   robot.ControllerEvent  robot/KukaSimulator.events     every violation, the controller's stop
//   robot.MotionTrial      robot/MotionExperiment.events  one per trial, with its result
//
// Only the robot plugin publishes these (core/Counter and test probes take any type), so they live
// here rather than in framework/messages. SI units (rad, rad/s, rad/s^2, m, m/s, s); times on the
// run clock. Enum values are part of the encoding (integers): append, never renumber.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "topspin/kuka/eki_stroke.h"
#include "topspin/kuka/setpoint_guard.h"
#include "topspin/reflect.h"
#include "topspin/robot/refusal.h"

namespace topspin::robot::nodes {

using Joints = Eigen::Matrix<double, 6, 1>;

struct PlannerEvent {
  static constexpr std::string_view kTypeName = "robot.PlannerEvent";
  static constexpr std::string_view kDoc =
      "A decision of the motion planner: start, stop, target accepted/refused/late, stroke done, hold.";
  enum class Kind : int {
    kStarted = 0,            // (re)started from `joints`; `start` says why
    kStopped = 1,            // the planner brakes to a stop; `stop` says why
    kTargetAccepted = 2,     // the first accepted target of a flight (updates are counted)
    kTargetRefused = 3,      // `refusal` and its numbers; `fallback`: what goes on instead
    kTargetLate = 4,         // the stroke arrives late_by after its hitting time (or later again)
    kUpdateRefusedLate = 5,  // an update would make the on-time running stroke late: kept it
    kStrokeDone = 6,         // the stroke of `flight` ended at arrival_time
    kRobotHolding = 7,       // the interface holds the robot: the planner waits, then restarts
  };
  // What runs instead of a refused target.
  enum class Fallback : int {
    kNone = 0,
    kRunningStroke = 1,   // the running, already verified stroke goes on
    kReadyPose = 2,       // the robot holds the ready pose
    kReturn = 3,          // the return to the ready pose goes on
    kToReady = 4,         // the motion to the ready pose goes on
    kBraking = 5,         // the planner is stopped (braking)
    kBlockPose = 6,       // the racket holds a block's pose
  };
  enum class Start : int { kFirst = 0, kAfterHold = 1, kAfterBlock = 2 };
  enum class Stop : int {
    kController = 0,         // the controller stopped or the session ended (robot_state ok = false)
    kCannotStart = 1,        // the start pose is invalid or has no safe path to the ready pose
    kNoSafeContinuation = 2, // no verified trajectory could continue: the planner braked
  };

  Kind kind = Kind::kStarted;
  double time = 0;             // s, run clock: when the planner decided
  std::int64_t flight = -1;    // the target's flight (-1: none)
  // The target (refused, accepted, late) in the table frame, and its hitting time.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  double hitting_time = 0;     // s, run clock, after latency compensation
  // Timing: when the racket arrives (stroke done: when the stroke ended), the fastest possible
  // duration, how late, and for a correction aimed short of its target by how much.
  double arrival_time = 0;     // s, run clock
  double minimum_time = 0;     // s
  double late_by = 0;          // s
  bool tracked = false;        // late: tracked as fast as possible (or aimed nearest)
  bool aimed_nearest = false;
  double shortfall = 0;        // m
  bool block = false;          // stroke done: it was a block
  // Refusals: the kind and what decided it (refusal.h: joint, value, limit for the limit kinds;
  // link, obstacle, clearance, margin for collisions).
  RefusalKind refusal = RefusalKind::kNone;
  std::int64_t joint = -1;
  double value = 0;
  double limit = 0;
  std::string link;
  std::string obstacle;
  double clearance = 0;        // m
  double margin = 0;           // m
  Fallback fallback = Fallback::kNone;
  Start start = Start::kFirst;
  Stop stop = Stop::kController;
  Joints joints = Joints::Zero();  // started: where (rad)
  std::int64_t cycle = 0;          // robot holding: the robot state's cycle
  bool persistent = false;         // robot holding: the hold outlasted a restart
  std::string reason;              // for people (logs); never parsed

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("kind", s.kind,
      "0 started, 1 stopped, 2 target accepted, 3 target refused, 4 target late, 5 update refused late, 6 stroke "
      "done, 7 robot holding");
    v("time", s.time, "s, run clock");
    v("flight", s.flight);
    v("position", s.position, "m, table frame");
    v("velocity", s.velocity, "m/s");
    v("hitting_time", s.hitting_time, "s, run clock");
    v("arrival_time", s.arrival_time, "s, run clock");
    v("minimum_time", s.minimum_time, "s");
    v("late_by", s.late_by, "s");
    v("tracked", s.tracked);
    v("aimed_nearest", s.aimed_nearest);
    v("shortfall", s.shortfall, "m");
    v("block", s.block);
    v("refusal", s.refusal,
      "0 none, 1 not started, 2 waiting for the robot, 3 planner stopped, 4 not finite, 5 not a rotation, 6 "
      "unreachable, 7 position limit, 8 singularity, 9 velocity limit, 10 acceleration limit, 11 no trajectory, 12 "
      "no joint path, 13 too late, 14 target collision, 15 stroke collision, 16 return collision, 17 no return");
    v("joint", s.joint, "0-based axis, -1 none");
    v("value", s.value, "rad, rad/s or rad/s^2 (too late: s)");
    v("limit", s.limit, "rad, rad/s or rad/s^2");
    v("link", s.link);
    v("obstacle", s.obstacle);
    v("clearance", s.clearance, "m");
    v("margin", s.margin, "m");
    v("fallback", s.fallback,
      "0 none, 1 running stroke, 2 ready pose, 3 return, 4 to ready, 5 braking, 6 block pose");
    v("start", s.start, "0 first, 1 after a hold, 2 after a block");
    v("stop", s.stop, "0 controller, 1 cannot start, 2 no safe continuation");
    v("joints", s.joints, "rad");
    v("cycle", s.cycle);
    v("persistent", s.persistent);
    v("reason", s.reason, "for people");
  }
};

// One joint target of an EKI command.
struct EkiTarget {
  Joints joints = Joints::Zero();  // rad
  bool approximate = false;        // C_PTP: blended into the next
  double velocity_percent = 100;   // PTP velocity, % of the axis limits
  double acceleration_percent = 100;
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("joints", s.joints, "rad");
    v("approximate", s.approximate);
    v("velocity_percent", s.velocity_percent, "% of the axis limits");
    v("acceleration_percent", s.acceleration_percent, "% of the axis limits");
  }
};

struct InterfaceEvent {
  static constexpr std::string_view kTypeName = "robot.InterfaceEvent";
  static constexpr std::string_view kDoc =
      "An event of a KUKA interface client (RSI: refusals, holds, late replies, silence; EKI: commands, refusals).";
  enum class Kind : int {
    // robot/KukaRsi: the RSI client's events, value for value kuka::RsiEventKind (rsi_client.h).
    kSessionStarted = 0,
    kSessionEnded = 1,
    kMalformedDatagram = 2,
    kOversizedDatagram = 3,
    kUnknownSender = 4,
    kIpocNotIncreasing = 5,
    kIpocGap = 6,
    kControllerReportedLate = 7,
    kSegmentRefused = 8,       // check, joint, value, limit, point
    kCommandRefused = 9,       // check, joint, value, limit
    kHoldStarted = 10,
    kHoldEnded = 11,
    kSendFailed = 12,
    kReplyOverBudget = 13,
    kEncodeFailed = 14,
    kSchedulingStall = 15,
    kCommandNotApplied = 16,
    kAsposTracking = 17,
    // robot/KukaRsi: no datagram for silence_cycles within a session (the controller stopped RSI,
    // or the connection was lost).
    kControllerSilent = 18,
    // robot/KukaEki.
    kEkiCommand = 32,          // command, seq, targets
    kTargetRefused = 33,       // eki_refusal
    kReturning = 34,
    kConnectFailed = 35,
  };
  // What an EKI command is for.
  enum class EkiCommand : int { kNone = 0, kReadyPose = 1, kReturn = 2, kFirstGuess = 3, kCorrection = 4, kStroke = 5 };
  // Why the EKI node refused a target.
  enum class EkiRefusal : int {
    kNone = 0,
    kNotConnected = 1,
    kInvalidTarget = 2,   // the stroke strategy refused the request: stroke_refusal says why
    kUnreachable = 3,     // no inverse kinematics solution for a pose
    kClientRefused = 4,   // the EKI client's checks refused the command (limits, collision, encoding)
  };

  Kind kind = Kind::kSessionStarted;
  double time = 0;                 // s, run clock: when the node published it
  // RSI.
  std::int64_t ipoc = 0;           // the controller cycle's IPOC (0: none)
  kuka::GuardVerdict check = kuka::GuardVerdict::kOk;  // a refusal's verdict
  std::int64_t joint = -1;         // the axis at fault, -1 none
  double value = 0;                // rad, rad/s or rad/s^2
  double limit = 0;
  std::int64_t point = -1;         // segment refused: the refused point's index
  std::int64_t cycles = 0;         // controller silent: cycles since the last datagram
  // EKI.
  std::int64_t flight = -1;
  EkiCommand command = EkiCommand::kNone;
  std::int64_t seq = 0;
  std::vector<EkiTarget> targets;
  double hitting_time = 0;         // s, run clock
  bool block = false;
  EkiRefusal eki_refusal = EkiRefusal::kNone;
  kuka::StrokeRefusal stroke_refusal = kuka::StrokeRefusal::kNone;
  // A stroke: how its targets were found, and what the controller model predicts for them at the
  // hitting time (racket to the target; racket velocity to the wanted one), when it predicted.
  enum class StrokeSource : int { kNone = 0, kHeuristic = 1, kModel = 2 };
  StrokeSource stroke_source = StrokeSource::kNone;
  std::optional<double> predicted_position_error;  // m
  std::optional<double> predicted_velocity_error;  // m/s
  std::string message;             // for people (the client's log line); never parsed

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("kind", s.kind,
      "RSI: 0 session started, 1 session ended, 2 malformed datagram, 3 oversized datagram, 4 unknown sender, 5 "
      "IPOC not increasing, 6 IPOC gap, 7 controller reported late, 8 segment refused, 9 command refused, 10 hold "
      "started, 11 hold ended, 12 send failed, 13 reply over budget, 14 encode failed, 15 scheduling stall, 16 "
      "command not applied, 17 ASPos tracking, 18 controller silent; EKI: 32 command, 33 target refused, 34 "
      "returning, 35 connect failed");
    v("time", s.time, "s, run clock");
    v("ipoc", s.ipoc);
    v("check", s.check,
      "0 ok, 1 no session, 2 not finite, 3 position limit, 4 velocity limit, 5 acceleration limit, 6 correction per "
      "cycle, 7 correction total (AXISCORRMON), 8 collision, 9 stopping distance");
    v("joint", s.joint, "0-based axis, -1 none");
    v("value", s.value, "rad, rad/s or rad/s^2");
    v("limit", s.limit, "rad, rad/s or rad/s^2");
    v("point", s.point);
    v("cycles", s.cycles);
    v("flight", s.flight);
    v("command", s.command, "0 none, 1 ready pose, 2 return, 3 first guess, 4 correction, 5 stroke");
    v("seq", s.seq);
    v("targets", s.targets);
    v("hitting_time", s.hitting_time, "s, run clock");
    v("block", s.block);
    v("eki_refusal", s.eki_refusal, "0 none, 1 not connected, 2 invalid target, 3 unreachable, 4 client refused");
    v("stroke_refusal", s.stroke_refusal, "0 none, 1 not finite, 2 hitting time passed, 3 inside the table");
    v("stroke_source", s.stroke_source, "0 none, 1 the two-pose heuristic, 2 optimised with the controller model");
    v("predicted_position_error", s.predicted_position_error, "m, controller model");
    v("predicted_velocity_error", s.predicted_velocity_error, "m/s, controller model");
    v("message", s.message, "for people");
  }
};

struct ControllerEvent {
  static constexpr std::string_view kTypeName = "robot.ControllerEvent";
  static constexpr std::string_view kDoc = "A violation of the simulated KR C4 controller, or its stop.";
  enum class Kind : int { kViolation = 0, kStopped = 1 };
  // The monitor that tripped, value for value kuka::ViolationKind (kuka_sim.h).
  enum class Violation : int {
    kPositionLimit = 0,
    kVelocityLimit = 1,
    kAccelerationLimit = 2,
    kCorrectionWindow = 3,   // AXISCORRMON (joint) or the Cartesian window (component)
    kRsiTimeout = 4,         // value: late replies counted, limit: the Timeout
    kUnreachable = 5,
    kProtocol = 6,
  };

  Kind kind = Kind::kViolation;
  double time = 0;                 // s, run clock: when the node published it
  std::int64_t cycle = 0;          // the controller's cycle
  double controller_time = 0;      // s, the controller's clock at the violation
  Violation violation = Violation::kPositionLimit;
  std::int64_t joint = -1;         // 0-based axis, -1 none
  std::int64_t component = -1;     // Cartesian window: 0..2 X, Y, Z, 3..5 A, B, C; -1 none
  double value = 0;                // rad, rad/s, rad/s^2; m or rad (Cartesian window); a count (timeout)
  double limit = 0;
  std::string message;             // for people (the violation's or the stop's text); never parsed

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("kind", s.kind, "0 violation, 1 stopped");
    v("time", s.time, "s, run clock");
    v("cycle", s.cycle);
    v("controller_time", s.controller_time, "s");
    v("violation", s.violation,
      "0 position limit, 1 velocity limit, 2 acceleration limit, 3 correction window, 4 RSI timeout, 5 unreachable, "
      "6 protocol");
    v("joint", s.joint, "0-based axis, -1 none");
    v("component", s.component, "Cartesian window: 0..2 X, Y, Z, 3..5 A, B, C; -1 none");
    v("value", s.value, "rad, rad/s, rad/s^2, m, or a count");
    v("limit", s.limit, "same unit as value");
    v("message", s.message, "for people");
  }
};

struct MotionTrial {
  static constexpr std::string_view kTypeName = "robot.MotionTrial";
  static constexpr std::string_view kDoc = "The result of one trial of a chapter 4.5 motion experiment.";
  enum class Experiment : int { kMove = 0, kVelocity = 1, kCorrections = 2 };
  enum class End : int { kReached = 0, kBackAtStart = 1, kTimeout = 2 };

  std::int64_t trial = 0;          // 1, 2, ...
  Experiment experiment = Experiment::kMove;
  bool ok = false;
  End end = End::kTimeout;
  double execution_time = 0;       // s (move, corrections; ok)
  double velocity_x = 0;           // m/s, at the closest approach (velocity; ok)
  double speed = 0;                // m/s, likewise
  double min_distance = 0;         // m, the closest approach to the target (velocity; ok)

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("trial", s.trial);
    v("experiment", s.experiment, "0 move, 1 velocity, 2 corrections");
    v("ok", s.ok);
    v("end", s.end, "0 reached, 1 back at the start, 2 timeout");
    v("execution_time", s.execution_time, "s");
    v("velocity_x", s.velocity_x, "m/s");
    v("speed", s.speed, "m/s");
    v("min_distance", s.min_distance, "m");
  }
};

}  // namespace topspin::robot::nodes

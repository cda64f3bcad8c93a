// The calibration boards `topspin calibrate` accepts, chosen by one spec string, and their
// detection in an image: the 4x11 asymmetric circle grid (calibration_board.h), the chessboard
// (sub-pixel corners) and the ChArUco board (OpenCV's aruco module, a chessboard with ArUco
// markers in its white squares, so a partly hidden board still yields identified corners).
//
// Spec strings (parse_board_spec):
//   circles:COLSxROWS:SPACING_M            circles:4x11:0.06
//   chessboard:COLSxROWS:SQUARE_M          chessboard:9x6:0.025   (inner corners)
//   charuco:COLSxROWS:SQUARE_M:MARKER_M:DICTIONARY
//                                          charuco:8x6:0.03:0.022:DICT_4X4_50   (squares)
// Every board point has an id (0 .. point_count()-1) and board coordinates (metres, z = 0);
// a detection returns the ids it found with their distorted pixel positions. Circle grids and
// chessboards are found whole or not at all; a ChArUco detection may hold any subset.
//
// Chessboard: cv::findChessboardCornersSB (accurate, copes with blur), else the classic
// findChessboardCorners (adaptive threshold, image normalised; at 1x and 2x as OpenCV's
// stereo_calib sample does) refined with cornerSubPix (11x11 window). The labelling is made
// unique: right-handed in the image (board x along a row, y down the columns) and starting at
// the corner whose square inside the grid is dark (boards with one odd and one even count of
// inner corners, the only ones parse_board_spec accepts: a half turn swaps that square's colour).
// A board whose edges are wider than `max_edge_width_px` (cv::estimateChessboardSharpness) is
// rejected as blurred.
// ChArUco: cv::aruco::detectMarkers + refineDetectedMarkers, then interpolateCornersCharuco;
// views with fewer than `min_charuco_corners` corners, or with all corners on one line, are
// rejected.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "topspin/vision/calibration_board.h"

namespace topspin::vision {

enum class BoardType { circles, chessboard, charuco };
const char* to_string(BoardType type);

struct BoardSpec {
  BoardType type = BoardType::circles;
  // circles: the grid (its cols, rows and spacing_m are the spec's fields).
  CircleGridSpec circles;
  // chessboard: inner corners per row / column; charuco: squares per row / column.
  int cols = 9, rows = 6;
  // Side of one square (m), chessboard and charuco.
  double square_m = 0.025;
  // ChArUco: side of a marker (m), < square_m.
  double marker_m = 0.0;
  // ChArUco: OpenCV predefined dictionary name (DICT_4X4_50, ..., DICT_APRILTAG_36h11).
  std::string dictionary;

  int point_count() const;
  // Board coordinates (m, z = 0) of every point, indexed by id.
  std::vector<Eigen::Vector3d> object_points() const;
  // Neighbouring point pairs and their true distance: the distance term of the bundle
  // adjustment. Circles: CircleGridSpec::neighbours(); corners: along rows, columns and the
  // square diagonals.
  std::vector<CircleGridSpec::Neighbour> neighbours() const;
  // A view may show part of the board (ChArUco only).
  bool partial_views() const { return type == BoardType::charuco; }
  // The spec string that parse_board_spec() reads back.
  std::string to_spec_string() const;
  // Throws std::invalid_argument naming the bad field.
  void validate() const;
};

// Parses a spec string (syntax above). Throws std::invalid_argument with a message naming the
// field: "board spec 'chessboard:9y6:0.025': field 2 (COLSxROWS): expected two integers such
// as 9x6, got '9y6'".
BoardSpec parse_board_spec(const std::string& text);

struct BoardDetectOptions {
  // Chessboard: reject a board whose average edge width exceeds this (px); <= 0: no check.
  // Default 6 px.
  double max_edge_width_px = 6.0;
  // ChArUco: fewest interpolated corners for a usable view. Default 8.
  int min_charuco_corners = 8;
};

struct BoardDetection {
  bool found = false;
  std::vector<int> ids;                  // point ids, ascending
  std::vector<Eigen::Vector2d> points;   // distorted pixels, same order as ids
  std::string reason;                    // why not found ("chessboard not found", "blurred ...")
  double edge_width_px = 0;              // chessboard sharpness (0 if not measured)
};

// Detects the board in a grey or BGR 8-bit image. Never throws for image content; throws
// std::invalid_argument for an invalid spec.
BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec, const BoardDetectOptions& options = {});

// The ChArUco board drawn by OpenCV (CharucoBoard::draw): square_px pixels per square, a white
// margin of margin_px around it; board point (x, y) in metres lies at image pixel
// (margin_px + x / square_m * square_px - 0.5, margin_px + y / square_m * square_px - 0.5).
// Throws std::invalid_argument unless spec is a ChArUco board.
cv::Mat draw_charuco_board(const BoardSpec& spec, int square_px, int margin_px);

}  // namespace topspin::vision

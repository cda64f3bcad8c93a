// `topspin calibrate` command (calibration_command.h).
#include "topspin/vision/calibration_command.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "topspin/vision/calibration.h"
#include "topspin/vision/calibration_synthetic.h"
#include "topspin/vision/calibration_target.h"

namespace topspin::vision {
namespace {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parse_double(const std::string& text, const std::string& option) {
  double v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || res.ec != std::errc() || res.ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw UsageError(option + ": expected a number, got '" + text + "'");
  }
  return v;
}

std::vector<double> parse_list(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    out.push_back(parse_double(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start), option));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

Eigen::Isometry3d pose_from(const std::vector<double>& v) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d aa(v[3], v[4], v[5]);
  if (aa.norm() > 1e-15) t.linear() = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return t;
}

// "VIEW:x,y,z,rx,ry,rz" (metres, angle-axis radians).
KnownBoardPose parse_board_pose(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw UsageError("--board-pose: expected VIEW:x,y,z,rx,ry,rz, got '" + text + "'");
  }
  const auto v = parse_list(text.substr(colon + 1), "--board-pose");
  if (v.size() != 6) throw UsageError("--board-pose: expected 6 numbers x,y,z,rx,ry,rz after the view name");
  return {text.substr(0, colon), pose_from(v)};
}

// Lines "view x y z rx ry rz"; '#' comments.
std::vector<KnownBoardPose> read_board_poses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open board-pose file");
  std::vector<KnownBoardPose> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    std::string view;
    std::vector<double> v(6);
    ls >> view;
    for (double& x : v) {
      if (!(ls >> x) || !std::isfinite(x)) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 'view x y z rx ry rz'");
      }
    }
    std::string extra;
    if (ls >> extra) throw std::runtime_error(path + ":" + std::to_string(line_no) + ": unexpected '" + extra + "'");
    out.push_back({view, pose_from(v)});
  }
  return out;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

std::string calibrate_usage() {
  return "usage: topspin calibrate --images DIR --output RIG.yaml [options]\n"
         "  --images DIR          one folder per camera (DIR/<camera_id>/<view>.png|jpg|bmp|tif);\n"
         "                        the same view name in every folder = the same board pose\n"
         "  --cameras ID,ID,...   instead: every camera's images lie in DIR itself, named\n"
         "                        <camera_id><view>.<ext> (left01.jpg, right01.jpg)\n"
         "  --output FILE         calibration YAML to write (docs/calibration-format.md)\n"
         "  --master ID           reference camera of the adjustment (default: first id)\n"
         "  --board SPEC          the calibration board (default circles:4x11:0.06):\n"
         "                          circles:COLSxROWS:SPACING_M     asymmetric circle grid\n"
         "                          chessboard:COLSxROWS:SQUARE_M   inner corners, e.g. 9x6:0.025\n"
         "                          charuco:COLSxROWS:SQUARE_M:MARKER_M:DICT   squares, e.g.\n"
         "                            charuco:8x6:0.03:0.022:DICT_4X4_50 (partial views count)\n"
         "  --grid COLSxROWS      circle grid size (same as --board circles:COLSxROWS:...)\n"
         "  --spacing M           circle grid row pitch in metres (default 0.06)\n"
         "  --max-edge-width PX   reject chessboard views with edges wider than PX (blur; default 6,\n"
         "                        0 = no check)\n"
         "  --min-points N        fewest board points in a partial (ChArUco) view (default 8)\n"
         "  --table-points FILE   known points, CSV point,x,y,z,camera,u,v (table frame, m; px)\n"
         "  --board-pose VIEW:x,y,z,rx,ry,rz   the board of VIEW lay at this pose in the table\n"
         "                        frame (m, angle-axis rad); repeatable\n"
         "  --board-poses FILE    lines 'view x y z rx ry rz'\n"
         "  --template FILE       rig YAML supplying fps, exposure and descriptions by camera id\n"
         "  --fps N, --exposure S defaults for cameras not in the template (150, 0.002)\n"
         "  --free-k3             estimate k3 as well (default: k3 = 0)\n"
         "  --no-refine-intrinsics  keep calibrateCamera's intrinsics in the adjustment\n"
         "  --truth FILE          compare the result with a known rig (synthetic sessions)\n"
         "exit status: 0 written, 1 calibration or file error, 2 usage error\n";
}

int run_calibrate_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  std::string images, output, table_points, board_poses_file, template_file, truth_file;
  std::vector<KnownBoardPose> boards;
  CalibrationOptions opt;
  ImageLayout layout;
  BoardDetectOptions detect;
  bool board_given = false, grid_given = false;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      const auto value = [&]() -> const std::string& {
        if (i + 1 >= args.size()) throw UsageError(a + ": missing value");
        return args[++i];
      };
      if (a == "--help" || a == "-h") {
        out << calibrate_usage();
        return 0;
      } else if (a == "--images") {
        images = value();
      } else if (a == "--output") {
        output = value();
      } else if (a == "--master") {
        opt.master_camera = value();
      } else if (a == "--board") {
        const std::string& spec = value();
        try {
          opt.board = parse_board_spec(spec);
        } catch (const std::invalid_argument& e) {
          throw UsageError(std::string("--board: ") + e.what());
        }
        board_given = true;
      } else if (a == "--cameras") {
        const std::string& list = value();
        std::size_t start = 0;
        while (true) {
          const std::size_t comma = list.find(',', start);
          const std::string id = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
          if (id.empty()) throw UsageError("--cameras: empty camera id in '" + list + "'");
          layout.camera_prefixes.push_back(id);
          if (comma == std::string::npos) break;
          start = comma + 1;
        }
      } else if (a == "--max-edge-width") {
        detect.max_edge_width_px = parse_double(value(), a);
        if (!(detect.max_edge_width_px >= 0)) throw UsageError("--max-edge-width: must be >= 0");
      } else if (a == "--min-points") {
        const double n = parse_double(value(), a);
        if (!(n >= 4 && n <= 10000) || n != std::floor(n)) throw UsageError("--min-points: expected an integer >= 4");
        detect.min_charuco_corners = static_cast<int>(n);
        opt.min_points_per_view = static_cast<int>(n);
      } else if (a == "--grid") {
        grid_given = true;
        const std::string& g = value();
        const std::size_t x = g.find('x');
        int cols = 0, rows = 0;
        const bool ok = x != std::string::npos &&
                        std::from_chars(g.data(), g.data() + x, cols).ptr == g.data() + x &&
                        std::from_chars(g.data() + x + 1, g.data() + g.size(), rows).ptr == g.data() + g.size();
        if (!ok || cols < 2 || rows < 2) throw UsageError("--grid: expected COLSxROWS such as 4x11, got '" + g + "'");
        opt.board.circles.cols = cols;
        opt.board.circles.rows = rows;
      } else if (a == "--spacing") {
        grid_given = true;
        auto& grid = opt.board.circles;
        grid.spacing_m = parse_double(value(), a);
        if (!(grid.spacing_m > 0)) throw UsageError("--spacing: must be > 0");
        grid.circle_diameter_m = 0.75 * grid.spacing_m;  // rendering only; keeps validate() happy
        grid.margin_m = std::max(grid.margin_m, grid.circle_diameter_m);
      } else if (a == "--table-points") {
        table_points = value();
      } else if (a == "--board-pose") {
        boards.push_back(parse_board_pose(value()));
      } else if (a == "--board-poses") {
        board_poses_file = value();
      } else if (a == "--template") {
        template_file = value();
      } else if (a == "--fps") {
        opt.default_fps = parse_double(value(), a);
        if (!(opt.default_fps > 0)) throw UsageError("--fps: must be > 0");
      } else if (a == "--exposure") {
        opt.default_exposure_s = parse_double(value(), a);
        if (!(opt.default_exposure_s >= 0)) throw UsageError("--exposure: must be >= 0");
      } else if (a == "--free-k3") {
        opt.fix_k3 = false;
      } else if (a == "--no-refine-intrinsics") {
        opt.refine_intrinsics = false;
      } else if (a == "--truth") {
        truth_file = value();
      } else {
        throw UsageError("unknown option '" + a + "'");
      }
    }
    if (images.empty()) throw UsageError("--images is required");
    if (output.empty()) throw UsageError("--output is required");
    if (board_given && grid_given && opt.board.type != BoardType::circles) {
      throw UsageError("--grid and --spacing describe the circle grid; this --board is a " +
                       std::string(to_string(opt.board.type)));
    }
  } catch (const UsageError& e) {
    err << "topspin calibrate: " << e.what() << "\n" << calibrate_usage();
    return 2;
  }

  try {
    std::vector<KnownPoint> points;
    if (!table_points.empty()) points = read_known_points_csv(table_points);
    if (!board_poses_file.empty()) {
      const auto more = read_board_poses(board_poses_file);
      boards.insert(boards.end(), more.begin(), more.end());
    }
    if (!template_file.empty()) opt.template_rig = domain::load_camera_rig(template_file);
    std::optional<domain::CameraRig> truth;
    if (!truth_file.empty()) truth = domain::load_camera_rig(truth_file);

    const FolderDetections det = detect_in_image_folders(images, opt.board, layout, detect);
    for (const auto& s : det.skips) err << "skip: camera " << s.camera << ", image " << s.image << ": " << s.reason << "\n";
    const CalibrationResult r = calibrate_rig(det.cameras, opt, points, boards);
    for (const auto& s : r.skips) {
      err << "skip: " << (s.camera.empty() ? "" : "camera " + s.camera + ", ") << "view " << s.image << ": " << s.reason << "\n";
    }
    if (!r.ok) {
      err << "topspin calibrate: calibration failed: " << r.message << "\n";
      return 1;
    }
    out << "board: " << opt.board.to_spec_string() << "\n";
    out << "camera    views partial  in BA  intrinsic px  stereo px (ref)    BA px before  after  epipolar px"
           " stereo  after\n";
    for (const auto& c : r.cameras) {
      out << std::left << std::setw(10) << c.id << std::right << std::setw(5) << c.views_detected << std::setw(8)
          << c.views_partial << std::setw(7) << c.views_in_adjustment << std::setw(14) << fixed(c.intrinsic_rms_px, 3)
          << std::setw(11) << fixed(c.stereo_rms_px, 3) << " (" << std::setw(5)
          << (c.stereo_reference.empty() ? "-" : c.stereo_reference) << ")" << std::setw(13)
          << fixed(c.initial_rms_px, 3) << std::setw(7) << fixed(c.final_rms_px, 3) << std::setw(19)
          << fixed(c.stereo_epipolar_px, 3) << std::setw(7) << fixed(c.final_epipolar_px, 3) << "\n";
    }
    out << "bundle adjustment: " << r.adjustment_views << " shared views, " << r.iterations << " iterations, RMS "
        << fixed(r.initial_rms_px, 3) << " px -> " << fixed(r.final_rms_px, 3) << " px\n";
    out << "average epipolar error: " << fixed(r.stereo_epipolar_px, 3) << " px after the stereo initialisation, "
        << fixed(r.final_epipolar_px, 3) << " px after the bundle adjustment\n";
    out << "neighbour distance error (eq. 19): RMS " << fixed(r.distance_rms_mm, 3) << " mm\n";
    if (r.table_frame) {
      out << "table frame: " << r.table_fit_points << " reference points, fit RMS " << fixed(r.table_fit_rms_mm, 2) << " mm\n";
    } else {
      out << "table frame: no reference points given; the rig is in camera " << r.master_camera << "'s frame\n";
    }
    std::ostringstream block;
    block << "calibration:\n  tool: topspin calibrate\n  master_camera: " << r.master_camera
          << "\n  table_frame: " << (r.table_frame ? "true" : "false") << "\n  shared_views: " << r.adjustment_views
          << "\n  board: \"" << opt.board.to_spec_string() << "\"\n  rms_reprojection_px: " << fixed(r.final_rms_px, 4)
          << "\n  epipolar_error_px: " << fixed(r.final_epipolar_px, 4) << "\n  neighbour_distance_rms_mm: "
          << fixed(r.distance_rms_mm, 4) << "\n  table_fit_rms_mm: " << fixed(r.table_fit_rms_mm, 3) << "\n";
    if (truth) {
      const RigComparison cmp = compare_rigs(r.rig, *truth, 500, 1);
      out << "against the true rig:\n";
      for (const auto& c : cmp.cameras) {
        out << "  " << c.id << ": centre " << fixed(c.centre_error_mm, 2) << " mm, rotation "
            << fixed(c.rotation_error_deg, 4) << " deg, focal " << fixed(c.focal_error_percent, 3)
            << " %, principal point " << fixed(c.principal_point_error_px, 2) << " px\n";
      }
      out << "  triangulation of " << cmp.points << " flight-volume points: RMS " << fixed(cmp.triangulation_rms_mm, 2)
          << " mm, max " << fixed(cmp.triangulation_max_mm, 2) << " mm\n";
      block << "  truth_triangulation_rms_mm: " << fixed(cmp.triangulation_rms_mm, 3) << "\n";
    }
    const std::string yaml = domain::camera_rig_to_yaml(r.rig) + block.str();
    std::ofstream file(output, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error(output + ": cannot open for writing");
    file << yaml;
    file.flush();
    if (!file) throw std::runtime_error(output + ": write error");
    out << "wrote " << output << "\n";
    return 0;
  } catch (const std::exception& e) {
    err << "topspin calibrate: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace topspin::vision

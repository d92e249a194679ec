// Finger grasps as image rectangles, from a view's per-pixel finger labels: what the grasp
// rectangle exports (GraspNet-1Billion rect, Jacquard) and the previews draw.
#pragma once

#include <vector>

#include "formats/scene.h"

namespace bingrasp {

struct FingerRect {
  double centre_u = 0, centre_v = 0;  // midpoint of the two contacts in the image (px)
  double theta_rad = 0;  // closing direction, from +u towards +v, in [-pi/2, pi/2) (bin centre)
  int bin = 0;           // angle bin k (theta = -90 deg + 15 deg k)
  double width_px = 0;   // distance between the contacts in the image
  double height_px = 0;  // jaw size across the closing direction
  double score = 0;      // (0, 1]: share of the 5x5 neighbourhood that succeeds at this bin
  int instance = 0;      // instance id of the grasped object
  int grasp_u = 0, grasp_v = 0;  // the labelled pixel the grasp came from
};

struct FingerRectOptions {
  double nms_radius_px = 6.0;  // a kept grasp suppresses others of its object this close
  int max_per_object = 16;     // grasps kept per object (best score first)
  double jaw_size_m = 0.02;    // rectangle side along the jaws, converted with fx / z
};

// Every pixel with labels/finger == success and angle bit k set is a candidate (pixel, k).
// Its score is the share of the 5x5 pixels around it whose bit k is set (local support: a
// grasp in the middle of a successful patch tolerates placement error). Per object the
// candidates are taken best first (ties: smaller v, u, k) and each suppresses the others of
// the object within nms_radius_px. The centre is the midpoint of the object's run along the
// closing line through the pixel (its silhouette edges, where top-down jaws make contact),
// not the pixel itself; the width is scores/finger_width (metres) x fx / z when present, else
// that run's length. Needs labels/finger, labels/finger_angles and depth (depth_gt preferred);
// returns nothing when they are absent.
std::vector<FingerRect> ExtractFingerRects(const ViewRecord& view,
                                           const FingerRectOptions& options);

}  // namespace bingrasp

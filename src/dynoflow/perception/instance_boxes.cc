#include "dynoflow/perception/instance_boxes.h"

#include <algorithm>
#include <utility>

namespace dynoflow::perception {

std::map<int, cv::Rect> InstanceBoxes(const cv::Mat& mask, const cv::Rect& bounds) {
  std::map<int, cv::Rect> boxes;
  for (int y = bounds.y; y < bounds.y + bounds.height; ++y) {
    const int* row = mask.ptr<int>(y);
    int last = 0;
    cv::Rect* box = nullptr;
    for (int x = bounds.x; x < bounds.x + bounds.width; ++x) {
      const int id = row[x];
      if (id <= 0) continue;
      if (id != last) {  // one map lookup per run of an id along the row
        box = &boxes.try_emplace(id, x, y, 1, 1).first->second;
        last = id;
      }
      *box |= cv::Rect(x, y, 1, 1);
    }
  }
  return boxes;
}

Eigen::Vector2f BoxMotionGuess(const Eigen::Vector2f& p, const cv::Rect& prev, const cv::Rect& cur,
                               const cv::Size& image) {
  // Whether the image cuts either box on the low or the high side of an axis.
  const auto cut_low = [](int prev_lo, int cur_lo) { return prev_lo <= 0 || cur_lo <= 0; };
  const auto cut_high = [](int prev_hi, int cur_hi, int limit) { return prev_hi >= limit || cur_hi >= limit; };
  const bool left = cut_low(prev.x, cur.x), right = cut_high(prev.br().x, cur.br().x, image.width);
  const bool top = cut_low(prev.y, cur.y), bottom = cut_high(prev.br().y, cur.br().y, image.height);
  double scale = 1.0;
  if (!top && !bottom) {
    scale = static_cast<double>(cur.height) / prev.height;
  } else if (!left && !right) {
    scale = static_cast<double>(cur.width) / prev.width;
  }
  scale = std::clamp(scale, 0.5, 2.0);
  // The anchor on one axis (previous, current): the high side when the low one is cut, the low side when the
  // high one is, else the middle.
  const auto anchor = [](bool low_cut, bool high_cut, int prev_lo, int prev_hi, int cur_lo, int cur_hi) {
    if (low_cut && !high_cut) return std::pair<double, double>(prev_hi, cur_hi);
    if (high_cut && !low_cut) return std::pair<double, double>(prev_lo, cur_lo);
    return std::pair<double, double>(0.5 * (prev_lo + prev_hi), 0.5 * (cur_lo + cur_hi));
  };
  const auto [x_prev, x_cur] = anchor(left, right, prev.x, prev.br().x, cur.x, cur.br().x);
  const auto [y_prev, y_cur] = anchor(top, bottom, prev.y, prev.br().y, cur.y, cur.br().y);
  return {static_cast<float>(x_cur + scale * (p.x() - x_prev)), static_cast<float>(y_cur + scale * (p.y() - y_prev))};
}

}  // namespace dynoflow::perception

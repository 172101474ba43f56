// tars-calib stereo --lcm URL: board views taken live from TARS_STEREO.
// A pair is kept when the board is found in both eyes, it is steady (its
// corners moved less than steady_px since the pair before) and it improves
// the coverage: it reaches image cells no kept view reached in an eye, or
// shows the board at a size and tilt no kept view had. A progress bar for
// coverage and view count goes to the terminal; the collection ends at the
// target count or on Ctrl+C (SIGINT/SIGTERM), and the kept pairs are then
// calibrated like photographs (stereo_calib.hpp).
#pragma once

#include "calib/board.hpp"

#include <opencv2/core.hpp>

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace tars::calib
{

struct LiveOptions {
    std::string url;
    int target_views = 15;  // --views N: stop after this many kept pairs
    double timeout_s = 30;  // --timeout S: wait for the first frame
    double steady_px = 1.5; // largest corner motion between two pairs
    int grid_cols = 8, grid_rows = 6;
};

// Coverage of the kept views: per eye the image cells (grid_cols x
// grid_rows) holding a corner, and the board poses seen (left eye: size x
// tilt about the board's x x tilt about its y, 3 bins each).
class LiveCoverage
{
  public:
    LiveCoverage(cv::Size image, int cols, int rows);
    // New cells (both eyes) and whether the pose bin is new, for a view
    // with these corners (left, right) and the board's corner grid.
    struct Gain {
        int cells = 0;
        bool pose = false;
        bool any() const
        {
            return cells > 0 || pose;
        }
    };
    Gain gain(const Board &b, const std::vector<int> &ids, const std::vector<cv::Point2f> &l,
              const std::vector<cv::Point2f> &r) const;
    void add(const Board &b, const std::vector<int> &ids, const std::vector<cv::Point2f> &l,
             const std::vector<cv::Point2f> &r);
    double fraction(int eye) const; // covered cells / all cells
    int poses() const;              // pose bins seen

  private:
    std::vector<int> cells(int eye, const std::vector<cv::Point2f> &pts) const;
    int pose_bin(const Board &b, const std::vector<int> &ids,
                 const std::vector<cv::Point2f> &pts) const;
    cv::Size size_;
    int cols_, rows_;
    std::vector<bool> cell_[2];
    std::vector<bool> pose_;
};

struct LivePair {
    cv::Mat grey[2];
};

using LiveProgress = std::function<void(const std::string &line, bool keep_line)>;

// Collects pairs until target_views are kept or `stop` is set. 0, or an
// exit code (1 no frames within timeout_s or undecodable images, 2 the URL)
// with *err. *kept holds the kept pairs in order.
int collect_live(const LiveOptions &o, const Board &b, const std::atomic<bool> &stop,
                 std::vector<LivePair> *kept, std::string *err, const LiveProgress &progress);

// "[#########-----------]" of width w for a fraction 0..1.
std::string progress_bar(double fraction, int w);

} // namespace tars::calib

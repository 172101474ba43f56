// libFuzzer target for the client's decoding of untrusted bytes
// (client/app/frame_rx, frame_decode; make fuzz): a TARS_STEREO datagram
// through decode_stereo and both images through decode_image, and the same
// bytes as a TARS_JOINT_STATE. The first input byte picks which fingerprint
// is forced onto the rest, so most inputs get past the fingerprint check.
//
// Properties (abort() on violation): no out-of-bounds access, UB or escaping
// exception (ASan/UBSan, and libFuzzer's -rss_limit_mb bounds what a frame
// may make us allocate); a frame that decodes has finite joints and images
// no larger than their declared sides.
#include "frame_decode.hpp"
#include "frame_rx.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

void put_hash(uint8_t *p, int64_t h)
{
    for (int i = 7; i >= 0; i--, h >>= 8)
        p[i] = uint8_t(h);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    if (len < 1)
        return 0;
    std::vector<uint8_t> b(data + 1, data + len);
    if (b.size() >= 8 && (data[0] & 3) == 1)
        put_hash(b.data(), tars::stereo_frame_t::getHash());
    else if (b.size() >= 8 && (data[0] & 3) == 2)
        put_hash(b.data(), tars::joint_state_t::getHash());
    std::string why;
    tars::stereo_frame_t f;
    if (tars::client::decode_stereo(b.data(), b.size(), &f, &why)) {
        if (!tars::client::joints_finite(f.joints))
            std::abort();
        const tars::image_t *im[2] = {&f.left, &f.right};
        for (int e = 0; e < 2; e++) {
            cv::Mat bgr;
            if (tars::client::decode_image(*im[e], e ? "right" : "left", &bgr, &why) &&
                (bgr.cols != im[e]->width || bgr.rows != im[e]->height))
                std::abort();
        }
    }
    tars::joint_state_t js;
    if (tars::client::decode_joint_state(b.data(), b.size(), &js, &why) &&
        !tars::client::joints_finite(js))
        std::abort();
    return 0;
}

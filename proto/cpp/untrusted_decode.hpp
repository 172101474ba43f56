// Decoding untrusted LCM bytes into the generated C++ types (issue 14).
//
// lcm-gen's C++ decoders trust the counts in the bytes: a negative int8
// count reaches std::vector::resize and a string length of 0 or less
// reaches std::string::assign, each throwing std::length_error, which in a
// typed lcm::LCM::subscribe handler ends the process; an int32 count of
// 0x7fffffff makes resize allocate gigabytes before the decoder sees that
// the bytes are not there. So every process subscribes raw and decodes
// through here:
//
//   decode_untrusted(rbuf->data, rbuf->data_size, &msg, &why)
//
// catches every exception, requires the message to be the whole datagram,
// and, for the types with an int32 count (server_status_t.num_faults, the
// two image_t.size of a stereo_frame_t), first walks the layout so that no
// count exceeds what the datagram can hold. False with *why. Allocates
// nothing before the checks. (tars-client's own frame path,
// client/app/frame_rx.hpp, checks every field of those two with messages
// of its own.)
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <type_traits>

#include "tars/server_status_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::untrusted
{

// A cursor over LCM's big-endian encoding that never reads past the end.
struct Walk {
    const uint8_t *b;
    size_t n, at;
    bool ok = true;
    void skip(size_t k)
    {
        if (!ok || n - at < k)
            ok = false;
        else
            at += k;
    }
    int64_t be(size_t k)
    {
        if (!ok || n - at < k) {
            ok = false;
            return 0;
        }
        uint64_t v = 0;
        for (size_t i = 0; i < k; i++)
            v = v << 8 | b[at + i];
        at += k;
        return k == 1 ? int8_t(v) : k == 4 ? int32_t(uint32_t(v)) : int64_t(v);
    }
    void str() // int32 length with its NUL, then the bytes
    {
        const int64_t len = be(4);
        if (len < 1)
            ok = false;
        else
            skip(size_t(len));
    }
    size_t left() const
    {
        return ok ? n - at : 0;
    }
};

// server_status_t (proto/server_status_t.lcm, in field order): the counts of
// cameras, faults and rejects each fit in what is left of the datagram.
inline bool server_status_counts_fit(const uint8_t *b, size_t n, std::string *why)
{
    Walk w{b, n, 0};
    w.skip(8 + 8 + 8); // fingerprint, utime, uptime_us
    const int64_t cams = w.be(1);
    for (int64_t i = 0; w.ok && i >= 0 && i < cams; i++) {
        w.str();                   // name
        w.str();                   // device
        w.skip(1 + 4 + 8 + 8 + 8); // state .. sequence_gaps
    }
    w.skip(8 + 8 + 8 + 4 + 4 + 1 + 4 + 1); // pairs .. master_link
    const int64_t faults = w.be(4);
    const bool fits = w.ok && cams >= 0 && faults >= 0 && uint64_t(faults) <= w.left() / 5;
    if (!fits && why)
        *why = "server_status_t: num_cameras " + std::to_string(cams) + " / num_faults " +
               std::to_string(faults) + " do not fit in the " + std::to_string(n) +
               "-byte datagram";
    return fits;
}

// stereo_frame_t: fingerprint, utime .. dropped_pairs (40 bytes), then two
// image_t (33 bytes up to and with size, then size bytes of data).
inline bool stereo_counts_fit(const uint8_t *b, size_t n, std::string *why)
{
    Walk w{b, n, 0};
    w.skip(8 + 40);
    for (int eye = 0; eye < 2; eye++) {
        w.skip(29);
        const int64_t size = w.be(4);
        if (w.ok && (size < 0 || uint64_t(size) > w.left())) {
            if (why)
                *why = std::string("stereo_frame_t: ") + (eye ? "right" : "left") + ".size " +
                       std::to_string(size) + " but " + std::to_string(w.left()) +
                       " bytes left in the datagram";
            return false;
        }
        w.skip(size_t(size));
    }
    if (!w.ok && why)
        *why = "stereo_frame_t: truncated";
    return w.ok;
}

template <class T> bool counts_fit(const uint8_t *, size_t, std::string *)
{
    return true; // int8 counts and strings only: the caught exceptions suffice
}
template <>
inline bool counts_fit<tars::server_status_t>(const uint8_t *b, size_t n, std::string *why)
{
    return server_status_counts_fit(b, n, why);
}
template <>
inline bool counts_fit<tars::stereo_frame_t>(const uint8_t *b, size_t n, std::string *why)
{
    return stereo_counts_fit(b, n, why);
}

// The generated decoder on bytes whose counts were already checked (by
// counts_fit below, or by a full layout walk such as the client's
// check_stereo_wire): exceptions caught, the message must be the whole
// datagram. False with *why.
template <class T> bool decode_whole(const void *data, size_t len, T *out, std::string *why)
{
    static_assert(std::is_class_v<T>, "a generated LCM type");
    if (len > size_t(INT32_MAX)) {
        if (why)
            *why = "longer than any LCM message";
        return false;
    }
    try {
        if (out->decode(data, 0, int(len)) == int(len))
            return true;
        if (why)
            *why = std::string(T::getTypeName()) + ": the generated decoder refused it";
    } catch (const std::exception &e) {
        if (why)
            *why = std::string(T::getTypeName()) + ": decoding threw " + e.what();
    }
    return false;
}

template <class T>
bool decode_untrusted(const void *data, size_t len, T *out, std::string *why = nullptr)
{
    return counts_fit<T>(static_cast<const uint8_t *>(data), len, why) &&
           decode_whole(data, len, out, why);
}

} // namespace tars::untrusted

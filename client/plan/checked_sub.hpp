// A quiet, counted subscription for an lcm-gen C type.
//
// lcm-gen's typed tars_X_t_subscribe() prints "error -1 decoding tars_X_t!!!"
// for every datagram that does not decode: anybody on the multicast group
// can fill the operator's terminal that way. CheckedSub subscribes raw,
// decodes with the generated decoder, counts what does not decode and hands
// only whole messages to the handler. Msg must hold no array of strings (a
// failed decode leaves such an array's pointers unset, and the cleanup after
// it would free them); the types used here (plan_status_t, joint_state_t,
// master_arm_t) hold none.
#pragma once

#include <lcm/lcm.h>

#include <climits>
#include <cstdint>

namespace tars::plan
{

template <typename Msg, int (*Decode)(const void *, int, int, Msg *), int (*Cleanup)(Msg *)>
class CheckedSub
{
  public:
    using Handler = void (*)(const lcm_recv_buf_t *, const char *, const Msg *, void *);

    CheckedSub() = default;
    CheckedSub(const CheckedSub &) = delete;
    CheckedSub &operator=(const CheckedSub &) = delete;
    ~CheckedSub()
    {
        unsubscribe();
    }

    // The handler sees only messages that decoded; *this must outlive the
    // subscription (it unsubscribes when destroyed).
    bool subscribe(lcm_t *lcm, const char *channel, Handler fn, void *user)
    {
        unsubscribe();
        lcm_ = lcm;
        fn_ = fn;
        user_ = user;
        sub_ = lcm_subscribe(lcm, channel, &CheckedSub::on_raw, this);
        return sub_ != nullptr;
    }
    void unsubscribe()
    {
        if (lcm_ && sub_)
            lcm_unsubscribe(lcm_, sub_);
        sub_ = nullptr;
    }
    uint64_t undecodable() const
    {
        return bad_;
    }

  private:
    static void on_raw(const lcm_recv_buf_t *rb, const char *channel, void *self_)
    {
        auto *self = static_cast<CheckedSub *>(self_);
        Msg m{};
        if (rb->data_size > INT_MAX || Decode(rb->data, 0, int(rb->data_size), &m) < 0) {
            // The generated decoder returns without freeing the arrays it
            // allocated before it failed (a count larger than the datagram:
            // up to ~2 KB a datagram, so a flood leaked without bound).
            // Cleanup frees what is set; m started zeroed.
            Cleanup(&m);
            ++self->bad_;
            return;
        }
        self->fn_(rb, channel, &m, self->user_);
        Cleanup(&m);
    }

    lcm_t *lcm_ = nullptr;
    lcm_subscription_t *sub_ = nullptr;
    Handler fn_ = nullptr;
    void *user_ = nullptr;
    uint64_t bad_ = 0;
};

} // namespace tars::plan

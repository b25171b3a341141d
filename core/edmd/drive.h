// The vibrated base: its exact motion z_b(t) and the exact time of a disk's
// next contact with it.
//
// WAVEFORMS (amplitude A = half the peak-to-peak stroke, frequency nu, phase
// p(t) = phase0 + nu (t - t0) in periods, f = p - floor(p); every waveform
// passes its mean height `offset` (0 unless retuned) moving up at p = 0):
//   triangle (the paper's "symmetric sawtooth"): kinks at p = 1/4 + k/2,
//     z = A 4f on [0, 1/4), A (2 - 4f) on [1/4, 3/4), A (4f - 4) on [3/4, 1);
//     speed +-4 A nu.
//   sawtooth: z = A (2 frac(p + 1/2) - 1): linear rise through the stroke 2A
//     over one period at 2 A nu, instantaneous return at p = 1/2 + k.
//   sine: z = A sin(2 pi p).
//   none: z = offset (static).
// v(t) is the right derivative (at a triangle kink, the speed after it).
//
// CONTACT (next_base_contact). The gap between the disk bottom and the base,
//   G(t) = z_d(t) - R - z_b(t),  z_d(t) = z + vz (t - t_now) - g (t - t_now)^2/2.
// A contact is a time with G <= 0 and G' < 0 (approaching in the base frame);
// the earliest such time is taken, found in relative time tau = t - t_now.
// 1. Window. The base lives in the band [zlo, zhi] = offset -+ A. While the
//    disk bottom is above zhi nothing can happen, so the search runs over the
//    times the bottom is at or below zhi: [0, first up-crossing of zhi] and
//    [next down-crossing of zhi, t_horizon] (level_z). The search always ends:
//    once the bottom is below zlo the gap is <= 0, and the first segment/piece
//    on which the base moves into the disk returns (a round-off overlap is
//    thus resolved as soon as the disk approaches, never left to grow).
// 2. Triangle and sawtooth: on each linear segment [ta, tb] of the base
//    (between kinks, or between drops) G is an exact quadratic:
//      G(ta + s) = c + b s - g s^2/2, c = G(ta), b = vz(ta) - v_seg.
//    c <= 0 and b < 0: contact at s = 0 (approaching while touching: this is
//      the disk resting on the base at a turning point, the base turning into
//      it). c <= 0, b >= 0 (separating): the next contact is the larger root
//      s+ = (b + sqrt(b^2 + 2 g c))/g; if b^2 + 2 g c < 0 the gap never opens
//      (round-off overlap) and the contact is when it turns to approach,
//      s = b/g. c > 0: s+ is the only positive root, written
//      -2 c/(b - sqrt(b^2 + 2 g c)) for b < 0 and (b + sqrt(...))/g for b >= 0.
//      g = 0 is the linear case. A root beyond tb belongs to a later segment.
//    The sawtooth's instantaneous return moves the base away from the disk
//    and is never a contact.
// 3. Sine: G'' = -g + A w^2 sin(w (t - t0) + 2 pi phase0), w = 2 pi nu. Its
//    zeros (sin = g/(A w^2), closed form) cut time into pieces where G' is
//    monotone; on each piece the root of G' (if any) is found by safeguarded
//    Newton/bisection, which cuts it into pieces where G is monotone; the
//    first decreasing piece with G <= 0 at its end holds the contact (its
//    start if G <= 0 already there), polished by safeguarded Newton/bisection
//    to round-off. Grazing touches are minima of G, i.e. piece ends: never
//    missed. If g >= A w^2 there are no zeros of G'': G' is monotone.
//
// NOTES FOR THE EVENT LOOP
// - Precision: times are absolute doubles, so z_b(t) carries an error of about
//   max_speed * ulp(t) (~1e-13 cm at t ~ 1e3 s); a checker of "never below the
//   base" needs a tolerance of that order, not zero.
// - A contact is returned with the base velocity of the segment the gap
//   closes on. Exactly at a triangle kink: the earlier segment's velocity if
//   the disk approaches the base in that segment's frame, else the later
//   one's; at the sawtooth's drop: the rising speed before it.
// - A disk exactly co-moving with the base (relative velocity 0 while
//   touching) under gravity gets a contact at once; collide_base then has
//   nothing to reverse. This only arises with e = 0 or a resting contact;
//   the loop must bound it (e.g. elastic below a small relative speed).
#pragma once

#include "core/edmd/config.h"
#include "core/edmd/predict.h"

namespace gran {

/// The exact motion of the base: z_b(t) for all t (absolute simulated time).
struct BaseMotion {
  Waveform waveform = Waveform::kTriangle;
  double amplitude = 0.0;  ///< A, cm: half the peak-to-peak stroke
  double frequency = 0.0;  ///< nu, Hz
  double phase0 = 0.0;     ///< phase in periods at t = t0
  double t0 = 0.0;         ///< s
  double offset = 0.0;     ///< mean height, cm (0 unless retuned() needed it)

  /// The base of a DriveDef (half stroke scale * amplitude), at phase 0 (mean
  /// height, moving up) at t = 0.
  static BaseMotion from(const DriveDef& drive);

  /// Phase in periods at time t (unwrapped).
  double phase(double t) const { return phase0 + frequency * (t - t0); }
  /// Height of the base at time t (right-continuous at the sawtooth's drop).
  double z(double t) const;
  /// Velocity of the base at time t (right derivative at kinks).
  double v(double t) const;
  /// Lowest and highest heights the base ever reaches.
  double z_min() const;
  double z_max() const;
  /// Largest |v| the base ever has: 4 A nu, 2 A nu, 2 pi A nu, or 0.
  double max_speed() const;

  /// The same waveform with a new amplitude and frequency from time t on,
  /// keeping the height continuous at t: the phase is chosen so that z(t) and
  /// the direction of motion are unchanged when |z(t) - offset| <= new
  /// amplitude; otherwise (the amplitude shrank past the current height) the
  /// new wave starts at its extreme nearest the old height (the sawtooth: at
  /// its bottom) and `offset` takes up the difference. Throws
  /// std::invalid_argument on amplitude < 0 or frequency <= 0 (unless kNone).
  BaseMotion retuned(double t, double amplitude, double frequency) const;
};

/// A predicted disk-base contact.
struct BaseContact {
  double t = kNever;  ///< absolute time of the contact, kNever if none
  double vb = 0.0;    ///< base velocity at the contact (use it in collide_base)
};

/// Next contact of the bottom (z - radius) of a disk with the base, after or
/// at t_now and at most at t_horizon (absolute times): the disk state z, vz is
/// at t_now. Contact only while approaching in the base frame; a disk touching
/// and separating does not re-collide; a disk overlapping and approaching
/// gets t_now. g >= 0.
BaseContact next_base_contact(double z, double vz, double g, double t_now, const BaseMotion& base,
                              double radius, double t_horizon);

}  // namespace gran

#pragma once
// NormalPart, DampingPart, TangentialPart, RollingPart, TwistingPart: what
// grains::ContactModel<Normal, Damping, Tangential, Rolling, Twisting> requires of its parts
// (contact/part_types.hpp describes each member; docs/extending.md shows parts written from
// outside). ContactModel states them on its parameters, so a part that lacks a member, or answers
// for double lanes only, is refused where the model is named, with the requirement that fails,
// instead of deep inside the contact pass once a scene steps. The lane kernel runs every part on
// doubles and on the SIMD type of core/simd.hpp (simd::Double), so the lane-wise members are
// required for both. Not checked here: checkpoint(a), whose archive type belongs to io/ (a part
// without it fails where a checkpoint is written), and mix(), needed only by grains::Materials.
#include <concepts>
#include <grains/contact/part_types.hpp>
#include <grains/contact/parts/none.hpp>
#include <grains/core/simd.hpp>
#include <string>
#include <type_traits>

namespace grains {

namespace detail {
/// The prepared normal part's lane-wise answer, on lanes V.
template <class P, class V>
concept ElasticOn = requires(const P& p, V v) {
  { p.template elastic<V>(v, v) } -> std::same_as<contact::Elastic<V>>;
};
/// What the damping's coefficient is handed to load m* on demand (the contact pass's loader).
template <class V>
struct LoadsMass {
  V operator()() const { return V(1.0); }
};
/// The prepared damping part's coefficient, on lanes V (the mass is loaded on demand).
template <class P, class V>
concept CoefficientOn = requires(const P& p, V v) {
  { p.template coefficient<V>(v, LoadsMass<V>{}) } -> std::convertible_to<V>;
};
/// The prepared rolling part's couple, on lanes V.
template <class P, class V>
concept RollingCoupleOn = requires(const P& p, const contact::RollingInput<V>& in) {
  { p.template couple<V>(in) } -> std::same_as<contact::Rolling<V>>;
};
/// The prepared twisting part's couple, on lanes V.
template <class P, class V>
concept TwistingCoupleOn = requires(const P& p, const contact::TwistingInput<V>& in) {
  { p.template couple<V>(in) } -> std::same_as<contact::Twisting<V>>;
};
/// What a couple part (rolling or twisting) has besides its couple: its parameters' check, a
/// prepared kernel built from the normal part, the damping's kernel and the tangential part,
/// and the time-step limit of its own oscillation.
template <class C, class N, class D, class T>
concept CouplePartBase = requires(const C& c, const N& n, const typename D::Prepared& d, const T& t,
                                  const contact::CoupleScale& s) {
  c.validate();
  typename C::Prepared;
  { c.prepared(n, d, t) } -> std::convertible_to<typename C::Prepared>;
  { c.time_step_limit(s) } -> std::convertible_to<TimeStepLimit>;
};
/// The prepared tangential part's force, on lanes V.
template <class P, class V>
concept TangentialForceOn = requires(const P& p, const contact::TangentialInput<V>& in) {
  { p.template force<V>(in) } -> std::same_as<contact::Tangential<V>>;
};
/// N::may_pull, where N declares it, is a static constexpr bool (the concept's message names this).
template <class N>
constexpr bool may_pull_is_a_static_constexpr_bool() {
  if constexpr (requires { N::may_pull; }) {
    constexpr bool constant = requires { typename std::bool_constant<N::may_pull>; };
    return constant && std::is_same_v<std::remove_cvref_t<decltype(N::may_pull)>, bool>;
  } else {
    return true;
  }
}
}  // namespace detail

/// Whether the normal part N's elastic force may be tensile (an adhesive part: it declares
/// `static constexpr bool may_pull = true;`; absent, false). ContactModel's clamp then cuts only
/// the damping's pull, never the part's own (contact/contact_model.hpp, docs/contacts.md).
template <class N>
inline constexpr bool may_pull = [] {
  if constexpr (requires { N::may_pull; })
    return bool(N::may_pull);
  else
    return false;
}();

/// A normal elastic part: its name, its parameters' check, its prepared kernel answering the
/// elastic force, stiffness and energy at an overlap, and the quantities the time-step and impact
/// checks need: contact_duration(m*, R*, v) [s], max_overlap(m*, R*, v) [m],
/// stiffness_at(overlap, R*) [N/m]. (restitution_factor(e), which contact::Restitution asks of
/// it, and rayleigh_time(R, rho), which the time-step limit takes where it exists, are optional;
/// so is may_pull, a static constexpr bool, true where the elastic force may be tensile.)
template <class N>
concept NormalPart = detail::may_pull_is_a_static_constexpr_bool<N>() &&
    requires(const N& n, double x) {
  { N::name } -> std::convertible_to<const char*>;
  n.validate();
  typename N::Prepared;
  { n.prepared() } -> std::convertible_to<typename N::Prepared>;
  { n.contact_duration(x, x, x) } -> std::convertible_to<double>;
  { n.max_overlap(x, x, x) } -> std::convertible_to<double>;
  { n.stiffness_at(x, x) } -> std::convertible_to<double>;
} && detail::ElasticOn<typename N::Prepared, double> &&
    detail::ElasticOn<typename N::Prepared, simd::Double>;

/// A normal damping part for the normal part N: its parameters' check, a prepared kernel built
/// from N giving the damping coefficient c [kg/s] from the stiffness (and m* on demand) and
/// ratio_factor(r), and detail() for messages.
template <class D, class N>
concept DampingPart = NormalPart<N> && requires(const D& d, const N& n, double x) {
  d.validate();
  typename D::Prepared;
  { d.prepared(n) } -> std::convertible_to<typename D::Prepared>;
  { d.prepared(n).ratio_factor(x) } -> std::convertible_to<double>;
  { d.detail() } -> std::convertible_to<std::string>;
} && detail::CoefficientOn<typename D::Prepared, double> &&
    detail::CoefficientOn<typename D::Prepared, simd::Double>;

/// A tangential part for the parts N and D: its parameters' check and a prepared kernel built
/// from both, which says whether it acts at all (active(); false runs the frictionless kernel)
/// and gives the tangential force, the displacement to keep and its stored energy.
template <class T, class N, class D>
concept TangentialPart = DampingPart<D, N> &&
    requires(const T& t, const N& n, const typename D::Prepared& d) {
  t.validate();
  typename T::Prepared;
  { t.prepared(n, d) } -> std::convertible_to<typename T::Prepared>;
  { t.prepared(n, d).active() } -> std::convertible_to<bool>;
} &&(std::same_as<typename T::Prepared, contact::Frictionless::Prepared> ||
     (detail::TangentialForceOn<typename T::Prepared, double> &&
      detail::TangentialForceOn<typename T::Prepared, simd::Double>));

/// A rolling part for the parts N, D, T: its parameters' check, time-step limit and a prepared
/// kernel (built from N, D's kernel and T) whose couple<V>(RollingInput) gives the couple on body
/// i, the rolling angle to keep and its stored energy, on double and SIMD lanes (the empty slot
/// contact::NoRolling answers zero, and ContactModel compiles no couple code for it).
template <class R, class N, class D, class T>
concept RollingPart = TangentialPart<T, N, D> && detail::CouplePartBase<R, N, D, T> &&
    detail::RollingCoupleOn<typename R::Prepared, double> &&
    detail::RollingCoupleOn<typename R::Prepared, simd::Double>;

/// A twisting part for the parts N, D, T: as RollingPart, with couple<V>(TwistingInput) giving
/// the couple about the normal, the twist angle to keep and its stored energy.
template <class W, class N, class D, class T>
concept TwistingPart = TangentialPart<T, N, D> && detail::CouplePartBase<W, N, D, T> &&
    detail::TwistingCoupleOn<typename W::Prepared, double> &&
    detail::TwistingCoupleOn<typename W::Prepared, simd::Double>;

}  // namespace grains

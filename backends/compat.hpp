// Kokkos 3.4 / 4.x differences, in one place. Everything else in rollerdem uses only the API common to both.
#pragma once
#include <Kokkos_Core.hpp>

#ifndef KOKKOS_VERSION
#error "rollerdem needs Kokkos >= 3.4 (KOKKOS_VERSION is not defined)"
#endif
#if KOKKOS_VERSION < 30400
#error "rollerdem needs Kokkos >= 3.4"
#endif

namespace rd::compat {

// Mathematical functions moved from Kokkos::Experimental to Kokkos in 4.0 (the old names were removed later).
#if KOKKOS_VERSION >= 40000
namespace kmath = ::Kokkos;
#else
namespace kmath = ::Kokkos::Experimental;
#endif

KOKKOS_INLINE_FUNCTION double sqrt(double x) { return kmath::sqrt(x); }
KOKKOS_INLINE_FUNCTION double fabs(double x) { return kmath::fabs(x); }
KOKKOS_INLINE_FUNCTION double pow(double x, double y) { return kmath::pow(x, y); }
KOKKOS_INLINE_FUNCTION double acos(double x) { return kmath::acos(x); }
KOKKOS_INLINE_FUNCTION double atan2(double y, double x) { return kmath::atan2(y, x); }
KOKKOS_INLINE_FUNCTION double sin(double x) { return kmath::sin(x); }
KOKKOS_INLINE_FUNCTION double cos(double x) { return kmath::cos(x); }
KOKKOS_INLINE_FUNCTION double log(double x) { return kmath::log(x); }
KOKKOS_INLINE_FUNCTION double exp(double x) { return kmath::exp(x); }
KOKKOS_INLINE_FUNCTION bool isfinite(double x) { return kmath::isfinite(x); }

// Initialisation settings: InitArguments (3.x, removed in 4.x) vs InitializationSettings (3.7+).
inline void initialize(int num_threads) {
#if KOKKOS_VERSION >= 30700
  Kokkos::InitializationSettings s;
  if (num_threads > 0) s.set_num_threads(num_threads);
  s.set_disable_warnings(true);
  Kokkos::initialize(s);
#else
  Kokkos::InitArguments a;
  a.num_threads = num_threads > 0 ? num_threads : -1;
  a.disable_warnings = true;
  Kokkos::initialize(a);
#endif
}

}  // namespace rd::compat

// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The time of step i, t_i = i dt, as the decimal a user expects (0.15, not 0.15000000000000002).
//
// The product i * dt in binary rounds twice (dt is already the double nearest to, say, 0.05),
// so 3 * 0.05 prints as 0.15000000000000002. Instead dt is read as its shortest decimal text
// D * 10^e (0.05 -> 5 * 10^-2; the text that `ddpd` itself prints for dt), i * D is formed exactly
// as an integer, and t_i is the double nearest to (i D) * 10^e: one correctly rounded
// multiplication or division by an exact power of ten. That double prints as the decimal
// i D 10^e (for the usual grids, up to 15 significant digits). Should i D not be exact
// (|i D| >= 2^53) or |e| > 22, it falls back to the plain product i * dt.

namespace ddpd::io {

double TimeAt(long long i, double dt);

}  // namespace ddpd::io

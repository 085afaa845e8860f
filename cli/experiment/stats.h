// Summary statistics and Welch's t-test for comparing per-seed results of two entries.
#pragma once

#include <vector>

namespace cimarl::experiment {

double mean(const std::vector<double>& x);        // 0 for an empty sample
double sample_std(const std::vector<double>& x);  // n - 1 in the denominator; 0 for n < 2

// Regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1] (continued fraction).
double incomplete_beta(double a, double b, double x);

// Student-t distribution with `df` degrees of freedom (df > 0, not necessarily integer).
double student_t_cdf(double t, double df);
double student_t_two_sided_p(double t, double df);  // P(|T| >= |t|)

struct WelchResult {
  bool valid = false;  // false when a sample has n < 2 or both variances are zero
  double t = 0;        // (mean(a) - mean(b)) / sqrt(var(a)/na + var(b)/nb)
  double df = 0;       // Welch-Satterthwaite
  double p = 1;        // two-sided
};

WelchResult welch_t_test(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace cimarl::experiment

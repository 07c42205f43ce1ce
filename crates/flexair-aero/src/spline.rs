//! Natural cubic splines in the reduced frequency, the interpolation of tabulated `Q(ik)`
//! between its points (p-k, an exact match at a non-tabulated `k`, the fit error at a given
//! `k`).
//!
//! Through points `(x_i, y_i)`, `x` strictly increasing: the piecewise cubic with continuous
//! first and second derivatives and zero second derivative at both ends ("natural"). The
//! second derivatives `s_i` solve the tridiagonal system
//! `h_{i-1}/6 s_{i-1} + (h_{i-1} + h_i)/3 s_i + h_i/6 s_{i+1} = (y_{i+1} - y_i)/h_i - (y_i - y_{i-1})/h_{i-1}`
//! (Thomas algorithm; `s_0 = s_{n-1} = 0`). With fewer than three points the spline is the
//! straight line (one point: the constant). Outside `[x_0, x_{n-1}]` it is continued linearly
//! with its end slope.

/// Second derivatives of the natural cubic spline through `(k, y)` (module docs).
pub fn natural_second(k: &[f64], y: &[f64]) -> Vec<f64> {
    let m = k.len();
    let mut s = vec![0.0; m];
    if m < 3 {
        return s;
    }
    let mut c = vec![0.0; m];
    let mut d = vec![0.0; m];
    for i in 1..m - 1 {
        let h0 = k[i] - k[i - 1];
        let h1 = k[i + 1] - k[i];
        let a = h0 / 6.0;
        let b = (h0 + h1) / 3.0;
        let cc = h1 / 6.0;
        let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denom = b - a * c[i - 1];
        c[i] = cc / denom;
        d[i] = (r - a * d[i - 1]) / denom;
    }
    for i in (1..m - 1).rev() {
        s[i] = d[i] - c[i] * s[i + 1];
    }
    s
}

/// Value at `x` of the spline through `(k, y)` with second derivatives `s`
/// ([`natural_second`]); linear continuation outside the points.
pub fn eval(k: &[f64], y: &[f64], s: &[f64], x: f64) -> f64 {
    let m = k.len();
    if m == 1 {
        return y[0];
    }
    if x >= k[m - 1] {
        let h = k[m - 1] - k[m - 2];
        let slope = (y[m - 1] - y[m - 2]) / h + h * (s[m - 2] + 2.0 * s[m - 1]) / 6.0;
        return y[m - 1] + slope * (x - k[m - 1]);
    }
    if x <= k[0] {
        let h = k[1] - k[0];
        let slope = (y[1] - y[0]) / h - h * (2.0 * s[0] + s[1]) / 6.0;
        return y[0] + slope * (x - k[0]);
    }
    let j = k.partition_point(|&v| v <= x).clamp(1, m - 1);
    let i = j - 1;
    let h = k[j] - k[i];
    let a = (k[j] - x) / h;
    let b = (x - k[i]) / h;
    a * y[i] + b * y[j] + ((a * a * a - a) * s[i] + (b * b * b - b) * s[j]) * h * h / 6.0
}

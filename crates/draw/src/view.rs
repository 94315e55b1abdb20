//! Orthographic views of points in 3-D: which plane a picture shows, and the 2 × 3 matrix that
//! takes a point there.

use std::fmt;

/// A direction a spatial arm is looked at from, as an orthographic projection
/// `(u, v) = P · (x, y, z)` with orthonormal rows (so lengths in the picture plane are metres
/// and the aspect is equal):
///
/// | view | looks along | `P` | picture axes |
/// | --- | --- | --- | --- |
/// | [`Front`](View::Front) | +y | `[[1, 0, 0], [0, 0, 1]]` | x right, z up |
/// | [`Side`](View::Side) | −x | `[[0, 1, 0], [0, 0, 1]]` | y right, z up |
/// | [`Top`](View::Top) | −z | `[[1, 0, 0], [0, 1, 0]]` | x right, y up |
/// | [`Isometric`](View::Isometric) | −(1, 1, 1)/√3 | `[[−1/√2, 1/√2, 0], [−1/√6, −1/√6, 2/√6]]` | z up, x to the lower left, y to the lower right |
///
/// Each view is right-handed: the picture's right × up is the direction towards the viewer
/// (−y, +x, +z and (1, 1, 1)/√3 in turn). The isometric view shows the three axes at 120° to
/// each other, each shortened by the same factor √(2/3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum View {
    /// The x–z plane, seen from −y.
    Front,
    /// The y–z plane, seen from +x.
    Side,
    /// The x–y plane, seen from +z.
    Top,
    /// The isometric view from (1, 1, 1).
    Isometric,
}

impl View {
    /// Every view, in the order of the 2 × 2 layout (left to right, top to bottom): top and
    /// isometric above, front and side below — the front view under the top view (the same x
    /// column) and beside the side view (the same z row), as in a third-angle drawing.
    pub const ALL: [View; 4] = [View::Top, View::Isometric, View::Front, View::Side];

    /// The projection matrix `P` (rows: the picture's horizontal and vertical axes in base
    /// coordinates).
    pub fn matrix(self) -> [[f64; 3]; 2] {
        let (a, b) = (std::f64::consts::FRAC_1_SQRT_2, 1.0 / 6f64.sqrt());
        match self {
            View::Front => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            View::Side => [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            View::Top => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            View::Isometric => [[-a, a, 0.0], [-b, -b, 2.0 * b]],
        }
    }

    /// `P · p`: where the point `p` (metres) lands in the picture plane (metres).
    pub fn project(self, p: [f64; 3]) -> (f64, f64) {
        let [u, v] = self.matrix();
        let dot = |r: [f64; 3]| r[0] * p[0] + r[1] * p[1] + r[2] * p[2];
        (dot(u), dot(v))
    }

    /// The view's name as the command line spells it: `front`, `side`, `top`, `iso`.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
            View::Isometric => "iso",
        }
    }

    /// The view a name means (`front`, `side`, `top`, `iso` or `isometric`).
    pub fn parse(name: &str) -> Option<View> {
        match name {
            "front" => Some(View::Front),
            "side" => Some(View::Side),
            "top" => Some(View::Top),
            "iso" | "isometric" => Some(View::Isometric),
            _ => None,
        }
    }

    /// A caption saying what the view shows, e.g. `front (x–z)`.
    pub fn caption(self) -> &'static str {
        match self {
            View::Front => "front (x–z)",
            View::Side => "side (y–z)",
            View::Top => "top (x–y)",
            View::Isometric => "isometric",
        }
    }

    /// The labels of the picture's horizontal and vertical axes; for the isometric view the
    /// picture-plane coordinates `u = (y − x)/√2`, `v = (2z − x − y)/√6`.
    pub fn axis_labels(self) -> (&'static str, &'static str) {
        match self {
            View::Front => ("x [m]", "z [m]"),
            View::Side => ("y [m]", "z [m]"),
            View::Top => ("x [m]", "y [m]"),
            View::Isometric => ("u = (y − x)/√2 [m]", "v = (2z − x − y)/√6 [m]"),
        }
    }

    /// Whether the picture's axes are base axes (all views but the isometric one).
    pub fn is_axis_aligned(self) -> bool {
        self != View::Isometric
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projections_take_the_axes_where_the_table_says() {
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        assert_eq!(View::Front.project([0.3, -0.2, 0.5]), (0.3, 0.5));
        assert_eq!(View::Side.project([0.3, -0.2, 0.5]), (-0.2, 0.5));
        assert_eq!(View::Top.project([0.3, -0.2, 0.5]), (0.3, -0.2));
        let close = |a: (f64, f64), b: (f64, f64)| {
            assert!(
                (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15,
                "{a:?} {b:?}"
            )
        };
        let s = (2.0f64 / 3.0).sqrt();
        close(View::Isometric.project(z), (0.0, s));
        close(
            View::Isometric.project(x),
            (-0.5f64.sqrt(), -(1.0 / 6f64.sqrt())),
        );
        close(
            View::Isometric.project(y),
            (0.5f64.sqrt(), -(1.0 / 6f64.sqrt())),
        );
        // The viewing direction projects to the origin.
        close(View::Isometric.project([1.0, 1.0, 1.0]), (0.0, 0.0));
        for v in View::ALL {
            let [a, b] = v.matrix();
            let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
            assert!((dot(a, a) - 1.0).abs() < 1e-15 && (dot(b, b) - 1.0).abs() < 1e-15);
            assert!(dot(a, b).abs() < 1e-15, "{v}: rows not orthogonal");
            // Right-handed: right × up points towards the viewer.
            let cross = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            let towards = match v {
                View::Front => [0.0, -1.0, 0.0],
                View::Side => [1.0, 0.0, 0.0],
                View::Top => [0.0, 0.0, 1.0],
                View::Isometric => [1.0 / 3f64.sqrt(); 3],
            };
            assert!((dot(cross, towards) - 1.0).abs() < 1e-15, "{v}");
            assert_eq!(View::parse(v.name()), Some(v));
        }
        // The isometric view shortens every axis alike: the axes are 120° apart.
        let (px, py, pz) = (
            View::Isometric.project(x),
            View::Isometric.project(y),
            View::Isometric.project(z),
        );
        for p in [px, py, pz] {
            assert!((p.0.hypot(p.1) - s).abs() < 1e-15);
        }
        assert!(((px.0 * py.0 + px.1 * py.1) / (s * s) + 0.5).abs() < 1e-15);
        assert_eq!(View::parse("diagonal"), None);
    }
}

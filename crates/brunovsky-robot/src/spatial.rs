//! The spatial-algebra core: 6-vectors, SE(3) placements and the rigid-body recursions of a serial
//! chain, written once over the scalar type ([`brunovsky_sym::Scalar`]: `f64` for numbers,
//! [`brunovsky_sym::Expr`] for the compiled programs, any other `Scalar` such as Taylor numbers).
//!
//! # Conventions (Featherstone's, in Pinocchio's ordering)
//! - A motion $m = (v, \omega)$ (linear first) and a force $f = (f, n)$ are `[S; 6]`, both
//!   expressed in a body frame.
//! - A placement ${}^aX_b = (R, p)$ maps coordinates of frame $b$ to frame $a$:
//!   $x_a = R x_b + p$. On motions ${}^aX_b\,(v,\omega) = (R v + p\times R\omega,\ R\omega)$
//!   ([`act_motion`]), on forces ${}^aX_b^*\,(f,n) = (R f,\ R n + p\times R f)$ ([`act_force`]);
//!   [`inv_motion`] and [`inv_force`] are the inverses.
//! - Spatial cross products: $(v,\omega)\times(v',\omega') = (\omega\times v' + v\times\omega',\
//!   \omega\times\omega')$, $(v,\omega)\times^*(f,n) = (\omega\times f,\ \omega\times n + v\times f)$.
//! - A rigid-body inertia ([`Inertia6`]) is $(m, h = m c, I_o)$ about the frame origin, acting as
//!   $I\,(v,\omega) = (m v - h\times\omega,\ I_o\omega + h\times v)$ with
//!   $I_o = I_c - m\[c\]_\times^2$.
//! - The chain ([`Chain`]): body $i$'s frame is its joint frame; ${}^{i-1}X_i(q_i) = P_i\,J_i(q_i)$
//!   with the fixed placement $P_i$ and the joint motion $J_i$ (a rotation by $q_i$ about the unit
//!   axis $a_i$, or a translation $q_i a_i$); the motion subspace is $S_i = (0, a_i)$ (revolute) or
//!   $(a_i, 0)$ (prismatic). Gravity enters as the base acceleration $(-g, 0)$.
//!
//! # Algorithms
//! - [`rnea`]: $\tau = M\ddot q + C\dot q + G$ (recursive Newton–Euler, body frames).
//! - [`crba`]: $M(q)$ by composite rigid bodies.
//! - [`coriolis`]: the Christoffel-consistent $C(q,\dot q)$ in $O(n^2)$ from composite inertias
//!   $I^C_k$ and composite $B^C_k$ in the base frame:
//!   $C_{ij} = S_i^T\,(I^C_k \dot S_j + B^C_k S_j)$, $k = \max(i, j)$, with
//!   $B(I, v) = \tfrac12\bigl((v\times^*) I - I (v\times) + (I v)\bar\times\bigr)$ and
//!   $\dot S_j = v_j\times S_j$; then $\dot M - 2C$ is skew-symmetric and $C\dot q$ is the RNEA
//!   bias.
//! - [`aba`]: forward dynamics by the articulated-body algorithm.
//! - [`forward_kinematics`]: the base-frame placement of every joint frame.
//!
//! Each joint adds its armature $a_i$ (reflected motor inertia) to $M_{ii}$, to $\tau_i$ as
//! $a_i\ddot q_i$ and to the ABA's $D_i$.
//!
//! ## References
//! - R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008 (RNEA §5.3, CRBA §6.2,
//!   ABA §7.3).
//! - S. Echeandia, P. M. Wensing, "Numerical methods to compute the Coriolis matrix and
//!   Christoffel symbols for rigid-body systems", J. Comput. Nonlinear Dyn. 16 (2021) 091004.
//! - J. Carpentier et al., "The Pinocchio C++ library", SII 2019 (the ordering and placements).

// index loops mirror the formulas
#![allow(clippy::needless_range_loop)]

use brunovsky_sym::Scalar;

use crate::robot::JointType;

/// A 3-vector.
pub type V3<S> = [S; 3];
/// A 3x3 matrix, rows.
pub type M3<S> = [[S; 3]; 3];
/// A spatial motion or force $(\text{linear}, \text{angular})$.
pub type V6<S> = [S; 6];
/// A 6x6 matrix, rows (articulated inertias, $B$).
pub type M6<S> = [[S; 6]; 6];

fn k<S: Scalar>(v: f64) -> S {
    S::from_f64(v)
}
fn z<S: Scalar>() -> S {
    S::zero()
}
/// $a \cdot b$.
pub fn dot3<S: Scalar>(a: &V3<S>, b: &V3<S>) -> S {
    a[0].clone() * &b[0] + a[1].clone() * &b[1] + a[2].clone() * &b[2]
}
/// $a \times b$.
pub fn cross3<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [
        a[1].clone() * &b[2] - a[2].clone() * &b[1],
        a[2].clone() * &b[0] - a[0].clone() * &b[2],
        a[0].clone() * &b[1] - a[1].clone() * &b[0],
    ]
}
fn add3<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    std::array::from_fn(|i| a[i].clone() + &b[i])
}
fn sub3<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    std::array::from_fn(|i| a[i].clone() - &b[i])
}
fn scale3<S: Scalar>(s: &S, a: &V3<S>) -> V3<S> {
    std::array::from_fn(|i| s.clone() * &a[i])
}
/// $R v$.
pub fn mul3<S: Scalar>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    std::array::from_fn(|i| dot3(&r[i], v))
}
/// $R^T v$.
pub fn mul3t<S: Scalar>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    std::array::from_fn(|j| r[0][j].clone() * &v[0] + r[1][j].clone() * &v[1] + r[2][j].clone() * &v[2])
}
/// $A B$.
pub fn mm3<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            a[i][0].clone() * &b[0][j] + a[i][1].clone() * &b[1][j] + a[i][2].clone() * &b[2][j]
        })
    })
}
fn lin<S: Scalar>(m: &V6<S>) -> V3<S> {
    [m[0].clone(), m[1].clone(), m[2].clone()]
}
fn ang<S: Scalar>(m: &V6<S>) -> V3<S> {
    [m[3].clone(), m[4].clone(), m[5].clone()]
}
fn join<S: Scalar>(a: V3<S>, b: V3<S>) -> V6<S> {
    let [a0, a1, a2] = a;
    let [b0, b1, b2] = b;
    [a0, a1, a2, b0, b1, b2]
}
/// $a \cdot b$ for 6-vectors (a motion against a force: power).
pub fn dot6<S: Scalar>(a: &V6<S>, b: &V6<S>) -> S {
    let mut s = a[0].clone() * &b[0];
    for i in 1..6 {
        s = s + a[i].clone() * &b[i];
    }
    s
}
fn add6<S: Scalar>(a: &V6<S>, b: &V6<S>) -> V6<S> {
    std::array::from_fn(|i| a[i].clone() + &b[i])
}
fn scale6<S: Scalar>(s: &S, a: &V6<S>) -> V6<S> {
    std::array::from_fn(|i| s.clone() * &a[i])
}
fn zero6<S: Scalar>() -> V6<S> {
    std::array::from_fn(|_| z())
}
fn mv6<S: Scalar>(m: &M6<S>, v: &V6<S>) -> V6<S> {
    std::array::from_fn(|i| dot6(&m[i], v))
}

/// A rigid transform ${}^aX_b = (R, p)$: $x_a = R x_b + p$ (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Placement<S> {
    /// Rotation $R$ (the axes of $b$ in $a$), rows.
    pub r: M3<S>,
    /// Translation $p$ (the origin of $b$ in $a$).
    pub p: V3<S>,
}

impl<S: Scalar> Placement<S> {
    /// The identity.
    pub fn identity() -> Self {
        Placement {
            r: std::array::from_fn(|i| std::array::from_fn(|j| if i == j { S::one() } else { z() })),
            p: std::array::from_fn(|_| z()),
        }
    }
    /// ${}^aX_b\,{}^bX_c$.
    pub fn compose(&self, other: &Placement<S>) -> Placement<S> {
        Placement {
            r: mm3(&self.r, &other.r),
            p: add3(&self.p, &mul3(&self.r, &other.p)),
        }
    }
    /// A point of $b$ in $a$: $R x + p$.
    pub fn point(&self, x: &V3<S>) -> V3<S> {
        add3(&mul3(&self.r, x), &self.p)
    }
}

impl Placement<f64> {
    /// The same placement in another scalar type.
    pub fn cast<S: Scalar>(&self) -> Placement<S> {
        Placement {
            r: self.r.map(|row| row.map(k)),
            p: self.p.map(k),
        }
    }
    /// $T(\text{xyz})\,R_z(\text{yaw}) R_y(\text{pitch}) R_x(\text{roll})$ (the URDF `origin` and
    /// the robot file's `tool`), with entries within `snap` of $0$ or $\pm1$ set exactly.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3], snap: f64) -> Placement<f64> {
        let [r, p, y] = rpy;
        let (sr, cr) = r.sin_cos();
        let (sp, cp) = p.sin_cos();
        let (sy, cy) = y.sin_cos();
        let m = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        Placement {
            r: m.map(|row| row.map(|x| snap_unit(x, snap))),
            p: xyz,
        }
    }
    /// The inverse ${}^bX_a = (R^T, -R^T p)$.
    pub fn inverse(&self) -> Placement<f64> {
        let rt: M3<f64> = std::array::from_fn(|i| std::array::from_fn(|j| self.r[j][i]));
        let p = mul3(&rt, &self.p).map(|x| -x);
        Placement { r: rt, p }
    }
}

/// `x` set to exactly $0$ or $\pm1$ when within `tol` of it.
pub fn snap_unit(x: f64, tol: f64) -> f64 {
    for v in [-1.0, 0.0, 1.0] {
        if (x - v).abs() <= tol {
            return v;
        }
    }
    x
}

/// ${}^aX_b\,m$ for a motion $m$ in $b$.
pub fn act_motion<S: Scalar>(x: &Placement<S>, m: &V6<S>) -> V6<S> {
    let w = mul3(&x.r, &ang(m));
    let v = add3(&mul3(&x.r, &lin(m)), &cross3(&x.p, &w));
    join(v, w)
}
/// ${}^aX_b^{-1}\,m$: a motion in $a$ expressed in $b$.
pub fn inv_motion<S: Scalar>(x: &Placement<S>, m: &V6<S>) -> V6<S> {
    let wa = ang(m);
    let v = mul3t(&x.r, &sub3(&lin(m), &cross3(&x.p, &wa)));
    join(v, mul3t(&x.r, &wa))
}
/// ${}^aX_b^*\,f$ for a force $f$ in $b$.
pub fn act_force<S: Scalar>(x: &Placement<S>, f: &V6<S>) -> V6<S> {
    let fa = mul3(&x.r, &lin(f));
    let n = add3(&mul3(&x.r, &ang(f)), &cross3(&x.p, &fa));
    join(fa, n)
}
/// The inverse of [`act_force`]: a force in $a$ expressed in $b$.
pub fn inv_force<S: Scalar>(x: &Placement<S>, f: &V6<S>) -> V6<S> {
    let fa = lin(f);
    let n = mul3t(&x.r, &sub3(&ang(f), &cross3(&x.p, &fa)));
    join(mul3t(&x.r, &fa), n)
}
/// $a \times b$ for motions.
pub fn cross_motion<S: Scalar>(a: &V6<S>, b: &V6<S>) -> V6<S> {
    let (v, w) = (lin(a), ang(a));
    let (v2, w2) = (lin(b), ang(b));
    join(add3(&cross3(&w, &v2), &cross3(&v, &w2)), cross3(&w, &w2))
}
/// $a \times^* f$ (a motion acting on a force).
pub fn cross_force<S: Scalar>(a: &V6<S>, f: &V6<S>) -> V6<S> {
    let (v, w) = (lin(a), ang(a));
    let (f3, n3) = (lin(f), ang(f));
    join(cross3(&w, &f3), add3(&cross3(&w, &n3), &cross3(&v, &f3)))
}

/// A rigid-body inertia about a frame's origin: mass $m$, first moment $h = m c$ and rotational
/// inertia $I_o$ about the origin (symmetric).
#[derive(Debug, Clone, PartialEq)]
pub struct Inertia6<S> {
    /// Mass $m$.
    pub m: S,
    /// First moment $h = m c$.
    pub h: V3<S>,
    /// $I_o = I_c - m \[c\]_\times^2$ (rows).
    pub io: M3<S>,
}

impl<S: Scalar> Inertia6<S> {
    /// Zero inertia.
    pub fn zero() -> Self {
        Inertia6 {
            m: z(),
            h: std::array::from_fn(|_| z()),
            io: std::array::from_fn(|_| std::array::from_fn(|_| z())),
        }
    }
    /// $I\,(v,\omega) = (m v - h\times\omega,\ I_o\omega + h\times v)$.
    pub fn apply(&self, mo: &V6<S>) -> V6<S> {
        let (v, w) = (lin(mo), ang(mo));
        let f = sub3(&scale3(&self.m, &v), &cross3(&self.h, &w));
        let n = add3(&mul3(&self.io, &w), &cross3(&self.h, &v));
        join(f, n)
    }
    /// The sum of two inertias in the same frame.
    pub fn add(&self, o: &Inertia6<S>) -> Inertia6<S> {
        Inertia6 {
            m: self.m.clone() + &o.m,
            h: add3(&self.h, &o.h),
            io: std::array::from_fn(|i| add3(&self.io[i], &o.io[i])),
        }
    }
    /// The inertia given in $b$ expressed in $a$ (${}^aX_b$): $h_a = R h + m p$,
    /// $I_{o,a} = R I_o R^T - \[h'\]\[p\] - \[p\]\[h'\] - m \[p\]^2$ with $h' = R h$.
    pub fn to_parent(&self, x: &Placement<S>) -> Inertia6<S> {
        let hr = mul3(&x.r, &self.h);
        let rio = mm3(&mm3(&x.r, &self.io), &transpose3(&x.r));
        let p = &x.p;
        // -[h'][p] - [p][h'] - m[p]^2 = (2 h'.p) I - h' p^T - p h'^T + m (|p|^2 I - p p^T) ... as
        // [a][b] = b a^T - (a.b) I
        let hp = dot3(&hr, p);
        let pp = dot3(p, p);
        let io = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let mut e = rio[i][j].clone()
                    - hr[i].clone() * &p[j]
                    - p[i].clone() * &hr[j]
                    - self.m.clone() * &(p[i].clone() * &p[j]);
                if i == j {
                    e = e + k::<S>(2.0) * &hp + self.m.clone() * &pp;
                }
                e
            })
        });
        Inertia6 {
            m: self.m.clone(),
            h: add3(&hr, &scale3(&self.m, p)),
            io,
        }
    }
    /// The 6x6 matrix of [`Inertia6::apply`].
    pub fn matrix(&self) -> M6<S> {
        let mut out: M6<S> = std::array::from_fn(|_| std::array::from_fn(|_| z()));
        for c in 0..6 {
            let mut e = zero6::<S>();
            e[c] = S::one();
            let col = self.apply(&e);
            for r in 0..6 {
                out[r][c] = col[r].clone();
            }
        }
        out
    }
}

impl Inertia6<f64> {
    /// Mass $m$, centre of mass $c = h/m$ ($0$ for a massless body) and the tensor about the
    /// centre of mass $I_c = I_o + m\[c\]_\times^2$ (rows), in the same frame.
    pub fn parts(&self) -> (f64, [f64; 3], [[f64; 3]; 3]) {
        let m = self.m;
        let c = if m > 0.0 { self.h.map(|h| h / m) } else { [0.0; 3] };
        let cc = dot3(&c, &c);
        let ic = std::array::from_fn(|a| {
            std::array::from_fn(|b| self.io[a][b] - m * (if a == b { cc } else { 0.0 } - c[a] * c[b]))
        });
        (m, c, ic)
    }
}

fn transpose3<S: Scalar>(r: &M3<S>) -> M3<S> {
    std::array::from_fn(|i| std::array::from_fn(|j| r[j][i].clone()))
}

/// One body of a [`Chain`] with the joint that moves it (numbers in `f64`, see the module
/// documentation for the frames).
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// $P_i$: the joint frame at $q_i = 0$ in the previous joint's frame (the base for $i = 1$).
    pub placement: Placement<f64>,
    /// The unit joint axis $a_i$ in the joint frame.
    pub axis: [f64; 3],
    /// The body's inertia about the joint-frame origin, in the joint frame.
    pub inertia: Inertia6<f64>,
    /// Armature $a_i$ (reflected motor inertia, kg m^2 or kg) added to $M_{ii}$.
    pub armature: f64,
}

/// A serial kinematic chain as placements, axes and inertias: what DH tables and URDF files both
/// become before the recursions (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Bodies, base to tip.
    pub bodies: Vec<Body>,
    /// Gravitational acceleration in the base frame.
    pub gravity: [f64; 3],
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// ${}^{i-1}X_i(q_i) = P_i J_i(q_i)$.
    pub fn joint_placement<S: Scalar>(&self, i: usize, q: &S) -> Placement<S> {
        let b = &self.bodies[i];
        let p: Placement<S> = b.placement.cast();
        let a: V3<S> = b.axis.map(k);
        let jm = match b.kind {
            JointType::Revolute => Placement {
                r: rodrigues(&b.axis, q),
                p: std::array::from_fn(|_| z()),
            },
            JointType::Prismatic => Placement {
                r: Placement::<S>::identity().r,
                p: scale3(q, &a),
            },
        };
        p.compose(&jm)
    }

    /// The motion subspace $S_i$ (joint frame).
    pub fn subspace<S: Scalar>(&self, i: usize) -> V6<S> {
        let b = &self.bodies[i];
        let a: V3<S> = b.axis.map(k);
        let o: V3<S> = std::array::from_fn(|_| z());
        match b.kind {
            JointType::Revolute => join(o, a),
            JointType::Prismatic => join(a, o),
        }
    }

    fn check<S>(&self, what: &str, v: &[S]) {
        assert_eq!(
            v.len(),
            self.dof(),
            "spatial: {what} must have {} entries",
            self.dof()
        );
    }
}

/// The rotation by `q` about the unit axis `a` (Rodrigues, $R = I + \sin q\,[a]_\times +
/// (1-\cos q)[a]_\times^2$), written so that a coordinate axis gives the plain $R_x, R_y, R_z$.
fn rodrigues<S: Scalar>(a: &[f64; 3], q: &S) -> M3<S> {
    let (s, c) = (q.sin(), q.cos());
    let v = S::one() - &c;
    let [x, y, zz] = *a;
    // entries: c + v a_i a_j (i==j), v a_i a_j -/+ s a_k
    let e = |i: usize, j: usize| -> S {
        let aij = a[i] * a[j];
        let diag = i == j;
        let mut out = if diag {
            if aij == 1.0 {
                S::one()
            } else {
                c.clone() + &(k::<S>(aij) * &v)
            }
        } else if aij == 0.0 {
            z()
        } else {
            k::<S>(aij) * &v
        };
        if !diag {
            // skew part: [a]x = [[0,-z,y],[z,0,-x],[-y,x,0]]
            let sk = match (i, j) {
                (0, 1) => -zz,
                (0, 2) => y,
                (1, 0) => zz,
                (1, 2) => -x,
                (2, 0) => -y,
                (2, 1) => x,
                _ => 0.0,
            };
            if sk != 0.0 {
                out = out + k::<S>(sk) * &s;
            }
        }
        out
    };
    std::array::from_fn(|i| std::array::from_fn(|j| e(i, j)))
}

/// Base-frame placements ${}^0X_i$ of every joint frame at `q`.
///
/// # Panics
/// If `q.len() != chain.dof()`.
#[track_caller]
pub fn forward_kinematics<S: Scalar>(chain: &Chain, q: &[S]) -> Vec<Placement<S>> {
    chain.check("q", q);
    let mut out: Vec<Placement<S>> = Vec::with_capacity(q.len());
    for (i, qi) in q.iter().enumerate() {
        let x = chain.joint_placement(i, qi);
        let o = match out.last() {
            Some(prev) => prev.compose(&x),
            None => x,
        };
        out.push(o);
    }
    out
}

/// Inverse dynamics by the recursive Newton–Euler algorithm:
/// $\tau = M(q)\ddot q + C(q,\dot q)\dot q + G(q)$ (armature included, no friction), with
/// gravity `gravity` in the base frame (pass the chain's, or zeros).
///
/// # Panics
/// If a vector does not have `chain.dof()` entries.
#[track_caller]
pub fn rnea<S: Scalar>(chain: &Chain, q: &[S], qd: &[S], qdd: &[S], gravity: [f64; 3]) -> Vec<S> {
    chain.check("q", q);
    chain.check("qd", qd);
    chain.check("qdd", qdd);
    let n = chain.dof();
    let xs: Vec<Placement<S>> = (0..n).map(|i| chain.joint_placement(i, &q[i])).collect();
    let mut f: Vec<V6<S>> = Vec::with_capacity(n);
    let mut v_prev = zero6::<S>();
    let mut a_prev: V6<S> = join(gravity.map(|g| k(-g)), std::array::from_fn(|_| z()));
    for i in 0..n {
        let s = chain.subspace::<S>(i);
        let vj = scale6(&qd[i], &s);
        let v = add6(&inv_motion(&xs[i], &v_prev), &vj);
        let a = add6(
            &add6(&inv_motion(&xs[i], &a_prev), &scale6(&qdd[i], &s)),
            &cross_motion(&v, &vj),
        );
        let inertia: Inertia6<S> = cast_inertia(&chain.bodies[i].inertia);
        let fi = add6(&inertia.apply(&a), &cross_force(&v, &inertia.apply(&v)));
        f.push(fi);
        v_prev = v;
        a_prev = a;
    }
    let mut tau: Vec<S> = vec![z(); n];
    for i in (0..n).rev() {
        let s = chain.subspace::<S>(i);
        let arm = chain.bodies[i].armature;
        tau[i] = dot6(&s, &f[i]);
        if arm != 0.0 {
            tau[i] = tau[i].clone() + k::<S>(arm) * &qdd[i];
        }
        if i > 0 {
            let fp = act_force(&xs[i], &f[i]);
            f[i - 1] = add6(&f[i - 1], &fp);
        }
    }
    tau
}

fn cast_inertia<S: Scalar>(i: &Inertia6<f64>) -> Inertia6<S> {
    Inertia6 {
        m: k(i.m),
        h: i.h.map(k),
        io: i.io.map(|r| r.map(k)),
    }
}

/// The joint-space inertia matrix $M(q)$ (row-major, symmetric, armature on the diagonal) by the
/// composite-rigid-body algorithm.
///
/// # Panics
/// If `q.len() != chain.dof()`.
#[track_caller]
pub fn crba<S: Scalar>(chain: &Chain, q: &[S]) -> Vec<Vec<S>> {
    chain.check("q", q);
    let n = chain.dof();
    let xs: Vec<Placement<S>> = (0..n).map(|i| chain.joint_placement(i, &q[i])).collect();
    let mut ic: Vec<Inertia6<S>> = chain.bodies.iter().map(|b| cast_inertia(&b.inertia)).collect();
    let mut m: Vec<Vec<S>> = vec![vec![z(); n]; n];
    for i in (0..n).rev() {
        let si = chain.subspace::<S>(i);
        let mut f = ic[i].apply(&si);
        let mut d = dot6(&si, &f);
        let arm = chain.bodies[i].armature;
        if arm != 0.0 {
            d = d + k::<S>(arm);
        }
        m[i][i] = d;
        for j in (0..i).rev() {
            f = act_force(&xs[j + 1], &f);
            let e = dot6(&chain.subspace::<S>(j), &f);
            m[i][j] = e.clone();
            m[j][i] = e;
        }
        if i > 0 {
            let moved = ic[i].to_parent(&xs[i]);
            ic[i - 1] = ic[i - 1].add(&moved);
        }
    }
    m
}

/// The pieces of $B(I, v)$ of one body (or a sum of bodies) in the base frame:
/// $B = \tfrac12\begin{pmatrix} 0 & -\[a\]_\times \\ \[b\]_\times & D - \[n\]_\times \end{pmatrix}$
/// with $a = \dot h + f$, $b = \dot h - f$, $D = \dot I_o$ and $(f, n) = I v$, where
/// $\dot h = m v_o + \omega\times h$ and
/// $\dot I_o = \[\omega\]_\times I_o - I_o\[\omega\]_\times - \[v_o\]_\times\[h\]_\times - \[h\]_\times\[v_o\]_\times$
/// are the rates of the body's inertia parameters ($\dot I = (v\times^*) I - I (v\times)$).
/// Sums of bodies add the pieces, so the composite $B^C_k$ costs 15 additions per body.
#[derive(Clone)]
struct BPieces<S> {
    a: V3<S>,
    b: V3<S>,
    d: M3<S>,
    n: V3<S>,
}

impl<S: Scalar> BPieces<S> {
    fn of(i: &Inertia6<S>, v: &V6<S>) -> BPieces<S> {
        let (vo, w) = (lin(v), ang(v));
        let hdot = add3(&scale3(&i.m, &vo), &cross3(&w, &i.h));
        let iv = i.apply(v);
        let (f, n) = (lin(&iv), ang(&iv));
        // [w] Io - Io [w]: column j of [w] Io is w x Io_j; row i of Io [w] is -(w x Io_i)
        let wio: M3<S> = {
            let cols: [V3<S>; 3] = std::array::from_fn(|j| {
                cross3(&w, &[i.io[0][j].clone(), i.io[1][j].clone(), i.io[2][j].clone()])
            });
            std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r].clone()))
        };
        // [v][h] + [h][v] = v h^T + h v^T - 2 (v.h) I
        let vh = dot3(&vo, &i.h);
        let d = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                // Io[w] = -( [w] Io )^T for symmetric Io
                let mut e =
                    wio[r][c].clone() + &wio[c][r] - vo[r].clone() * &i.h[c] - i.h[r].clone() * &vo[c];
                if r == c {
                    e = e + k::<S>(2.0) * &vh;
                }
                e
            })
        });
        BPieces {
            a: add3(&hdot, &f),
            b: sub3(&hdot, &f),
            d,
            n,
        }
    }
    fn add(&self, o: &BPieces<S>) -> BPieces<S> {
        BPieces {
            a: add3(&self.a, &o.a),
            b: add3(&self.b, &o.b),
            d: std::array::from_fn(|r| add3(&self.d[r], &o.d[r])),
            n: add3(&self.n, &o.n),
        }
    }
    /// $B S$.
    fn apply(&self, s: &V6<S>) -> V6<S> {
        let (sv, sw) = (lin(s), ang(s));
        let half = k::<S>(0.5);
        let l = cross3(&self.a, &sw).map(|x| -(half.clone() * &x));
        let an = add3(
            &sub3(&cross3(&self.b, &sv), &cross3(&self.n, &sw)),
            &mul3(&self.d, &sw),
        );
        join(l, an.map(|x| half.clone() * &x))
    }
    /// $B^T S$, with $B^T = \tfrac12\begin{pmatrix} 0 & -\[b\]_\times \\ \[a\]_\times & D + \[n\]_\times \end{pmatrix}$.
    fn apply_t(&self, s: &V6<S>) -> V6<S> {
        let (sv, sw) = (lin(s), ang(s));
        let half = k::<S>(0.5);
        let l = cross3(&self.b, &sw).map(|x| -(half.clone() * &x));
        let an = add3(
            &add3(&cross3(&self.a, &sv), &cross3(&self.n, &sw)),
            &mul3(&self.d, &sw),
        );
        join(l, an.map(|x| half.clone() * &x))
    }
}

/// The Christoffel-consistent Coriolis matrix $C(q,\dot q)$ (row-major) in $O(n^2)$ (see the
/// module documentation): $\dot M - 2C$ is skew-symmetric and $C\dot q$ equals
/// [`rnea`]$(q, \dot q, 0)$ without gravity.
///
/// # Panics
/// If `q` or `qd` does not have `chain.dof()` entries.
#[track_caller]
pub fn coriolis<S: Scalar>(chain: &Chain, q: &[S], qd: &[S]) -> Vec<Vec<S>> {
    world_pass(chain, q, qd, None).1
}

/// $M(q)$, $C(q, \dot q)$ and $G(q)$ (gravity `gravity` in the base frame) from one base-frame
/// pass: the composite inertias $I^C_k$ of the Coriolis recursion give
/// $M_{ik} = S_i^T I^C_k S_k$ ($i \le k$, armature on the diagonal) and
/// $G_k = S_k^T I^C_k a_g = a_g \cdot (I^C_k S_k)$ with $a_g = (-g, 0)$, so the three share
/// their kinematics and composites. Equal to [`crba`], [`coriolis`] and [`rnea`]$(q, 0, 0)$.
///
/// # Panics
/// If `q` or `qd` does not have `chain.dof()` entries.
#[track_caller]
#[allow(clippy::type_complexity)]
pub fn mass_coriolis_gravity<S: Scalar>(
    chain: &Chain,
    q: &[S],
    qd: &[S],
    gravity: [f64; 3],
) -> (Vec<Vec<S>>, Vec<Vec<S>>, Vec<S>) {
    let (mg, c) = world_pass(chain, q, qd, Some(gravity));
    let (m, g) = mg.expect("world_pass with gravity returns M and G");
    (m, c, g)
}

#[allow(clippy::type_complexity)]
fn world_pass<S: Scalar>(
    chain: &Chain,
    q: &[S],
    qd: &[S],
    gravity: Option<[f64; 3]>,
) -> (Option<(Vec<Vec<S>>, Vec<S>)>, Vec<Vec<S>>) {
    chain.check("q", q);
    chain.check("qd", qd);
    let n = chain.dof();
    let oxs = forward_kinematics(chain, q);
    // base-frame motion subspaces, velocities, dS = v x S, composite inertias and B pieces
    let mut s0: Vec<V6<S>> = Vec::with_capacity(n);
    let mut ds0: Vec<V6<S>> = Vec::with_capacity(n);
    let mut ic: Vec<Inertia6<S>> = Vec::with_capacity(n);
    let mut bc: Vec<BPieces<S>> = Vec::with_capacity(n);
    let mut v = zero6::<S>();
    for i in 0..n {
        let si = act_motion(&oxs[i], &chain.subspace::<S>(i));
        v = add6(&v, &scale6(&qd[i], &si));
        ds0.push(cross_motion(&v, &si));
        s0.push(si);
        let inertia: Inertia6<S> = cast_inertia::<S>(&chain.bodies[i].inertia).to_parent(&oxs[i]);
        bc.push(BPieces::of(&inertia, &v));
        ic.push(inertia);
    }
    for i in (0..n.saturating_sub(1)).rev() {
        ic[i] = ic[i].add(&ic[i + 1]);
        bc[i] = bc[i].add(&bc[i + 1]);
    }
    let mut cm: Vec<Vec<S>> = vec![vec![z(); n]; n];
    let mut mm: Vec<Vec<S>> = vec![vec![z(); n]; n];
    let mut gv: Vec<S> = vec![z(); n];
    for kk in 0..n {
        // column kk, rows i <= kk: S_i . (IC_k dS_k + BC_k S_k)
        let f = add6(&ic[kk].apply(&ds0[kk]), &bc[kk].apply(&s0[kk]));
        for i in 0..=kk {
            cm[i][kk] = dot6(&s0[i], &f);
        }
        // row kk, columns j < kk: (IC_k S_k) . dS_j + (BC_k^T S_k) . S_j
        let p = ic[kk].apply(&s0[kk]);
        let qv = bc[kk].apply_t(&s0[kk]);
        for j in 0..kk {
            cm[kk][j] = dot6(&p, &ds0[j]) + dot6(&qv, &s0[j]);
        }
        if let Some(g) = gravity {
            for i in 0..=kk {
                let mut e = dot6(&s0[i], &p);
                if i == kk && chain.bodies[kk].armature != 0.0 {
                    e = e + k::<S>(chain.bodies[kk].armature);
                }
                mm[i][kk] = e.clone();
                mm[kk][i] = e;
            }
            gv[kk] = -(k::<S>(g[0]) * &p[0] + k::<S>(g[1]) * &p[1] + k::<S>(g[2]) * &p[2]);
        }
    }
    (gravity.map(|_| (mm, gv)), cm)
}

/// Forward dynamics by the articulated-body algorithm: $\ddot q = M^{-1}(\tau - C\dot q - G)$
/// (armature included, no friction: pass $\tau - F(\dot q)$ to include it), with gravity
/// `gravity` in the base frame.
///
/// # Panics
/// If a vector does not have `chain.dof()` entries.
#[track_caller]
pub fn aba<S: Scalar>(chain: &Chain, q: &[S], qd: &[S], tau: &[S], gravity: [f64; 3]) -> Vec<S> {
    chain.check("q", q);
    chain.check("qd", qd);
    chain.check("tau", tau);
    let n = chain.dof();
    let xs: Vec<Placement<S>> = (0..n).map(|i| chain.joint_placement(i, &q[i])).collect();
    let ss: Vec<V6<S>> = (0..n).map(|i| chain.subspace::<S>(i)).collect();
    let mut cbias: Vec<V6<S>> = Vec::with_capacity(n);
    let mut ia: Vec<M6<S>> = Vec::with_capacity(n);
    let mut pa: Vec<V6<S>> = Vec::with_capacity(n);
    let mut v = zero6::<S>();
    for i in 0..n {
        let vj = scale6(&qd[i], &ss[i]);
        v = add6(&inv_motion(&xs[i], &v), &vj);
        cbias.push(cross_motion(&v, &vj));
        let inertia: Inertia6<S> = cast_inertia(&chain.bodies[i].inertia);
        pa.push(cross_force(&v, &inertia.apply(&v)));
        ia.push(inertia.matrix());
    }
    let mut u_vec: Vec<V6<S>> = vec![zero6(); n];
    let mut d_inv: Vec<S> = vec![z(); n];
    let mut u: Vec<S> = vec![z(); n];
    for i in (0..n).rev() {
        let ui = mv6(&ia[i], &ss[i]);
        let mut d = dot6(&ss[i], &ui);
        let arm = chain.bodies[i].armature;
        if arm != 0.0 {
            d = d + k::<S>(arm);
        }
        let dinv = S::one() / d;
        let uu = tau[i].clone() - dot6(&ss[i], &pa[i]);
        if i > 0 {
            // Ia = IA - U U^T / D ; pa = pA + Ia c + U u / D
            let mut iam: M6<S> = ia[i].clone();
            let ud: V6<S> = scale6(&dinv, &ui);
            for r in 0..6 {
                for c in r..6 {
                    let e = iam[r][c].clone() - ud[r].clone() * &ui[c];
                    iam[r][c] = e.clone();
                    iam[c][r] = e;
                }
            }
            let pnew = add6(&add6(&pa[i], &mv6(&iam, &cbias[i])), &scale6(&uu, &ud));
            let moved = inertia_to_parent(&xs[i], &iam);
            for r in 0..6 {
                for c in r..6 {
                    let e = ia[i - 1][r][c].clone() + &moved[r][c];
                    ia[i - 1][r][c] = e.clone();
                    ia[i - 1][c][r] = e;
                }
            }
            pa[i - 1] = add6(&pa[i - 1], &act_force(&xs[i], &pnew));
        }
        u_vec[i] = ui;
        d_inv[i] = dinv;
        u[i] = uu;
    }
    let mut qdd: Vec<S> = vec![z(); n];
    let mut a_prev: V6<S> = join(gravity.map(|g| k(-g)), std::array::from_fn(|_| z()));
    for i in 0..n {
        let a = add6(&inv_motion(&xs[i], &a_prev), &cbias[i]);
        let qi = d_inv[i].clone() * &(u[i].clone() - dot6(&u_vec[i], &a));
        a_prev = add6(&a, &scale6(&qi, &ss[i]));
        qdd[i] = qi;
    }
    qdd
}

fn block<S: Scalar>(m: &M6<S>, r0: usize, c0: usize) -> M3<S> {
    std::array::from_fn(|i| std::array::from_fn(|j| m[r0 + i][c0 + j].clone()))
}

/// $R A R^T$ for a symmetric $A$, given $R A$: the upper triangle computed, the lower mirrored.
fn sym_rart<S: Scalar>(ra: &M3<S>, r: &M3<S>) -> M3<S> {
    let mut out: M3<S> = std::array::from_fn(|_| std::array::from_fn(|_| z()));
    for i in 0..3 {
        for j in i..3 {
            let e = dot3(&ra[i], &r[j]);
            out[i][j] = e.clone();
            out[j][i] = e;
        }
    }
    out
}

fn skew<S: Scalar>(p: &V3<S>) -> M3<S> {
    [
        [z(), -p[2].clone(), p[1].clone()],
        [p[2].clone(), z(), -p[0].clone()],
        [-p[1].clone(), p[0].clone(), z()],
    ]
}

/// A symmetric 6x6 inertia-like matrix $\begin{pmatrix} A & B \\ B^T & D \end{pmatrix}$ in $b$
/// expressed in $a$: ${}^aX_b^*\, I\, {}^aX_b^{-1}$ by blocks: with $A' = R A R^T$,
/// $B' = R B R^T$, $D' = R D R^T$ and $P = \[p\]_\times$, the result is
/// $\begin{pmatrix} A' & B' - A'P \\ \cdot & D' + P B' + (P B')^T - P A' P \end{pmatrix}$.
fn inertia_to_parent<S: Scalar>(x: &Placement<S>, im: &M6<S>) -> M6<S> {
    let r = &x.r;
    let a1 = sym_rart(&mm3(r, &block(im, 0, 0)), r);
    let b1 = mm3(&mm3(r, &block(im, 0, 3)), &transpose3(r));
    let d1 = sym_rart(&mm3(r, &block(im, 3, 3)), r);
    let pm = skew(&x.p);
    let ap = mm3(&a1, &pm);
    let pb = mm3(&pm, &b1);
    let mut out: M6<S> = std::array::from_fn(|_| std::array::from_fn(|_| z()));
    for i in 0..3 {
        for j in 0..3 {
            let e = b1[i][j].clone() - &ap[i][j];
            out[i][3 + j] = e.clone();
            out[3 + j][i] = e;
        }
        for j in i..3 {
            out[i][j] = a1[i][j].clone();
            out[j][i] = a1[i][j].clone();
            // (P A' P)_ij = P_i . (A' P)_:j
            let pap =
                pm[i][0].clone() * &ap[0][j] + pm[i][1].clone() * &ap[1][j] + pm[i][2].clone() * &ap[2][j];
            let e = d1[i][j].clone() + &pb[i][j] + &pb[j][i] - pap;
            out[3 + i][3 + j] = e.clone();
            out[3 + j][3 + i] = e;
        }
    }
    out
}

/// The rigid-body inertia of a link from its mass, centre of mass `com` and inertia `ic` about
/// the centre of mass, all in frame $b$, expressed about the origin of frame $a$ (${}^aX_b$).
pub fn link_inertia(x: &Placement<f64>, mass: f64, com: [f64; 3], ic: [[f64; 3]; 3]) -> Inertia6<f64> {
    let h = com.map(|c| mass * c);
    // I_o = I_c - m [c]^2 = I_c + m (|c|^2 I - c c^T)
    let cc = dot3(&com, &com);
    let io = std::array::from_fn(|i| {
        std::array::from_fn(|j| ic[i][j] + mass * (if i == j { cc } else { 0.0 } - com[i] * com[j]))
    });
    Inertia6 { m: mass, h, io }.to_parent(x)
}

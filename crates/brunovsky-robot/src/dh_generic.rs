//! The numeric recursive Newton–Euler algorithm of [`crate::rnea()`] written over any
//! [`Scalar`] (f64, Taylor series, expressions), on the DH table of a [`Robot`] directly:
//! the same recursions, line for line, as `rnea.rs`.

use brunovsky_sym::Scalar;

use crate::robot::{DhConvention, JointType, Robot, snapped_cos_sin};

type V3<S> = [S; 3];
type M3<S> = [[S; 3]; 3];

fn c<S: Scalar>(x: f64) -> S {
    S::from_f64(x)
}
fn zero3<S: Scalar>() -> V3<S> {
    [S::zero(), S::zero(), S::zero()]
}
fn add<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [a[0].clone() + &b[0], a[1].clone() + &b[1], a[2].clone() + &b[2]]
}
fn scale<S: Scalar>(s: &S, a: &V3<S>) -> V3<S> {
    [s.clone() * &a[0], s.clone() * &a[1], s.clone() * &a[2]]
}
fn cross<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [
        a[1].clone() * &b[2] - a[2].clone() * &b[1],
        a[2].clone() * &b[0] - a[0].clone() * &b[2],
        a[0].clone() * &b[1] - a[1].clone() * &b[0],
    ]
}
fn dot<S: Scalar>(a: &V3<S>, b: &V3<S>) -> S {
    a[0].clone() * &b[0] + a[1].clone() * &b[1] + a[2].clone() * &b[2]
}
/// `r v`.
fn mul<S: Scalar>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    [dot(&r[0], v), dot(&r[1], v), dot(&r[2], v)]
}
/// `r^T v`.
fn mul_t<S: Scalar>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    let col = |j: usize| [r[0][j].clone(), r[1][j].clone(), r[2][j].clone()];
    [dot(&col(0), v), dot(&col(1), v), dot(&col(2), v)]
}
fn constant<S: Scalar>(v: [f64; 3]) -> V3<S> {
    [c(v[0]), c(v[1]), c(v[2])]
}

/// The link transform of `Robot::link_transform` with `q` of any scalar type.
fn link_transform<S: Scalar>(robot: &Robot, i: usize, q: &S) -> (M3<S>, V3<S>) {
    let j = &robot.joints[i];
    let (theta, d) = match j.kind {
        JointType::Revolute => (q.clone() + &c(j.theta), c::<S>(j.d)),
        JointType::Prismatic => (c::<S>(j.theta), q.clone() + &c(j.d)),
    };
    let (st, ct) = (theta.sin(), theta.cos());
    let (ca, sa) = snapped_cos_sin(j.alpha);
    let (ca, sa) = (c::<S>(ca), c::<S>(sa));
    let z = S::zero;
    match robot.convention {
        DhConvention::Standard => (
            [
                [ct.clone(), -(st.clone() * &ca), st.clone() * &sa],
                [st.clone(), ct.clone() * &ca, -(ct.clone() * &sa)],
                [z(), sa.clone(), ca.clone()],
            ],
            [c::<S>(j.a) * &ct, c::<S>(j.a) * &st, d],
        ),
        DhConvention::Modified => (
            [
                [ct.clone(), -st.clone(), z()],
                [st.clone() * &ca, ct.clone() * &ca, -sa.clone()],
                [st.clone() * &sa, ct * &sa, ca.clone()],
            ],
            [c(j.a), -(sa * &d), ca * &d],
        ),
    }
}

/// $\tau = M(q)\ddot q + C(q,\dot q)\dot q + G(q)$ (plus the armature term when `armature`) over
/// any scalar, gravity `gravity`.
///
/// # Panics
/// If `q`, `qd` or `qdd` does not have `robot.dof()` entries.
pub(crate) fn rnea_dh<S: Scalar>(robot: &Robot, q: &[S], qd: &[S], qdd: &[S], gravity: [f64; 3], armature: bool) -> Vec<S> {
    let n = robot.dof();
    assert!(q.len() == n && qd.len() == n && qdd.len() == n, "rnea_dh: wrong lengths");
    let ez: V3<S> = constant([0.0, 0.0, 1.0]);
    let mut rot = Vec::with_capacity(n);
    let mut pos = Vec::with_capacity(n);
    for (i, qi) in q.iter().enumerate() {
        let (r, p) = link_transform(robot, i, qi);
        rot.push(r);
        pos.push(p);
    }
    let mut f_link: Vec<V3<S>> = Vec::with_capacity(n);
    let mut n_link: Vec<V3<S>> = Vec::with_capacity(n);
    let (mut w_prev, mut wd_prev) = (zero3::<S>(), zero3::<S>());
    let mut a_prev: V3<S> = constant([-gravity[0], -gravity[1], -gravity[2]]);
    for i in 0..n {
        let j = &robot.joints[i];
        let rt = &rot[i];
        let revolute = j.kind == JointType::Revolute;
        let (w, wd, a);
        match robot.convention {
            DhConvention::Standard => {
                let z = mul_t(rt, &ez);
                let pstar = mul_t(rt, &pos[i]);
                let w_in = mul_t(rt, &w_prev);
                if revolute {
                    w = add(&w_in, &scale(&qd[i], &z));
                    wd = add(&add(&mul_t(rt, &wd_prev), &scale(&qdd[i], &z)), &cross(&w_in, &scale(&qd[i], &z)));
                    a = add(&add(&mul_t(rt, &a_prev), &cross(&wd, &pstar)), &cross(&w, &cross(&w, &pstar)));
                } else {
                    w = w_in;
                    wd = mul_t(rt, &wd_prev);
                    let two_qd = qd[i].clone() * &c(2.0);
                    a = add(
                        &add(
                            &add(&mul_t(rt, &a_prev), &scale(&qdd[i], &z)),
                            &cross(&w, &scale(&two_qd, &z)),
                        ),
                        &add(&cross(&wd, &pstar), &cross(&w, &cross(&w, &pstar))),
                    );
                }
            }
            DhConvention::Modified => {
                let p = &pos[i];
                let a_o = add(&add(&a_prev, &cross(&wd_prev, p)), &cross(&w_prev, &cross(&w_prev, p)));
                let w_in = mul_t(rt, &w_prev);
                if revolute {
                    w = add(&w_in, &scale(&qd[i], &ez));
                    wd = add(&add(&mul_t(rt, &wd_prev), &scale(&qdd[i], &ez)), &cross(&w_in, &scale(&qd[i], &ez)));
                    a = mul_t(rt, &a_o);
                } else {
                    w = w_in;
                    wd = mul_t(rt, &wd_prev);
                    let two_qd = qd[i].clone() * &c(2.0);
                    a = add(&add(&mul_t(rt, &a_o), &cross(&w, &scale(&two_qd, &ez))), &scale(&qdd[i], &ez));
                }
            }
        }
        let r: V3<S> = constant(j.com);
        let ac = add(&add(&a, &cross(&wd, &r)), &cross(&w, &cross(&w, &r)));
        let im = j.inertia.matrix();
        let inertia: M3<S> = std::array::from_fn(|a| std::array::from_fn(|b| c(im[(a, b)])));
        f_link.push(scale(&c(j.mass), &ac));
        n_link.push(add(&mul(&inertia, &wd), &cross(&w, &mul(&inertia, &w))));
        w_prev = w;
        wd_prev = wd;
        a_prev = a;
    }
    let mut tau = vec![S::zero(); n];
    let (mut f_next, mut n_next) = (zero3::<S>(), zero3::<S>());
    for i in (0..n).rev() {
        let j = &robot.joints[i];
        let r: V3<S> = constant(j.com);
        let (fn_i, nn_i) = if i + 1 < n {
            (mul(&rot[i + 1], &f_next), mul(&rot[i + 1], &n_next))
        } else {
            (zero3(), zero3())
        };
        let (f, m, z) = match robot.convention {
            DhConvention::Standard => {
                let pstar = mul_t(&rot[i], &pos[i]);
                let f = add(&fn_i, &f_link[i]);
                let m = add(
                    &add(&nn_i, &cross(&pstar, &fn_i)),
                    &add(&cross(&add(&pstar, &r), &f_link[i]), &n_link[i]),
                );
                (f, m, mul_t(&rot[i], &ez))
            }
            DhConvention::Modified => {
                let p_next = if i + 1 < n { pos[i + 1].clone() } else { zero3() };
                let f = add(&fn_i, &f_link[i]);
                let m = add(&add(&nn_i, &cross(&p_next, &fn_i)), &add(&cross(&r, &f_link[i]), &n_link[i]));
                (f, m, ez.clone())
            }
        };
        let mut t = match j.kind {
            JointType::Revolute => dot(&m, &z),
            JointType::Prismatic => dot(&f, &z),
        };
        if armature {
            t = t + &(c::<S>(j.gear * j.gear * j.motor_inertia) * &qdd[i]);
        }
        tau[i] = t;
        f_next = f;
        n_next = m;
    }
    tau
}

/// $M(q)$ by $n$ RNEA passes with unit accelerations, no velocity and no gravity (the fallback
/// for a chain without a composite-rigid-body algorithm).
pub(crate) fn mass_matrix_dh(robot: &Robot, q: &[f64], armature: bool) -> nalgebra::DMatrix<f64> {
    let n = robot.dof();
    let zero = vec![0.0; n];
    let mut m = nalgebra::DMatrix::zeros(n, n);
    let mut e = vec![0.0; n];
    for j in 0..n {
        e.fill(0.0);
        e[j] = 1.0;
        let col = rnea_dh(robot, q, &zero, &e, [0.0; 3], armature);
        for i in 0..n {
            m[(i, j)] = col[i];
        }
    }
    m
}

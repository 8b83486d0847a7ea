//! The numeric recursive Newton–Euler algorithm: $\tau = M(q)\ddot q + C(q,\dot q)\dot q + G(q)$
//! in `f64` with nalgebra, independent of the symbolic model (it never builds $M$ or $C$), so
//! that the two check each other.
//!
//! Outward, in link frame $i$ ($R_i = {}^{i-1}R_i$, $\hat z$ the joint axis, $p$ the link vector):
//! $\omega_i = R_i^T\omega_{i-1} + \dot q_i \hat z$,
//! $\dot\omega_i = R_i^T\dot\omega_{i-1} + \ddot q_i \hat z + R_i^T\omega_{i-1}\times\dot q_i\hat z$,
//! the origin acceleration $a_i$ by the convention's rigid-body formula, the centre-of-mass
//! acceleration $a_{c,i} = a_i + \dot\omega_i\times r_i + \omega_i\times(\omega_i\times r_i)$ and
//! $F_i = m_i a_{c,i}$, $N_i = I_i\dot\omega_i + \omega_i\times I_i\omega_i$; inward, the force and
//! moment balances of each link give the joint torques $\tau_i = n_i\cdot\hat z$ (revolute) or
//! $f_i\cdot\hat z$ (prismatic), plus the armature term $G_i^2 J_{m,i}\ddot q_i$. Gravity enters as
//! the base acceleration $a_0 = -g$.
//!
//! ## References
//! - J. Y. S. Luh, M. W. Walker, R. P. C. Paul, "On-line computational scheme for mechanical
//!   manipulators", ASME J. Dyn. Syst. Meas. Control 102 (1980) 69–76 (standard DH).
//! - J. J. Craig, *Introduction to Robotics*, 3rd ed., §6.5 (modified DH).

use nalgebra::{Matrix3, Vector3};

use crate::robot::{DhConvention, Geometry, JointType, Robot};

/// Inverse dynamics by the recursive Newton–Euler algorithm (no friction; see
/// [`Robot::friction`]): $\tau = M(q)\ddot q + C(q,\dot q)\dot q + G(q)$, with gravity
/// `gravity` (pass `robot.gravity`, or zeros for none). A DH robot runs the DH recursion above
/// (independent of [`crate::spatial`], which the symbolic model uses); a URDF robot runs
/// [`crate::spatial::rnea`] in `f64`.
///
/// # Panics
/// If `q`, `qd` or `qdd` does not have `robot.dof()` entries.
pub fn rnea(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64], gravity: [f64; 3]) -> Vec<f64> {
    match robot.geometry {
        Geometry::Dh(convention) => rnea_dh(robot, convention, q, qd, qdd, gravity),
        Geometry::Urdf => crate::spatial::rnea(&robot.chain(true), q, qd, qdd, gravity),
    }
}

/// Forward dynamics $\ddot q = M^{-1}(\tau - C\dot q - G)$ by the articulated-body algorithm in
/// `f64` ([`crate::spatial::aba`]; armature included, no friction: pass
/// $\tau - F(\dot q)$ from [`Robot::friction`] to include it).
///
/// # Panics
/// If `q`, `qd` or `tau` does not have `robot.dof()` entries.
pub fn aba(robot: &Robot, q: &[f64], qd: &[f64], tau: &[f64], gravity: [f64; 3]) -> Vec<f64> {
    crate::spatial::aba(&robot.chain(true), q, qd, tau, gravity)
}

fn rnea_dh(
    robot: &Robot,
    convention: DhConvention,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: [f64; 3],
) -> Vec<f64> {
    let n = robot.dof();
    assert!(
        q.len() == n && qd.len() == n && qdd.len() == n,
        "rnea: q, qd, qdd must have {n} entries"
    );
    let ez = Vector3::z();
    let mut rot = Vec::with_capacity(n);
    let mut pos = Vec::with_capacity(n);
    for (i, &qi) in q.iter().enumerate() {
        let (r, p) = robot.dh_transform(convention, i, qi);
        rot.push(r);
        pos.push(p);
    }
    let mut w = vec![Vector3::zeros(); n];
    let mut wd = vec![Vector3::zeros(); n];
    let mut a = vec![Vector3::zeros(); n];
    let mut f_link = vec![Vector3::zeros(); n];
    let mut n_link = vec![Vector3::zeros(); n];
    let (mut w_prev, mut wd_prev) = (Vector3::zeros(), Vector3::zeros());
    let mut a_prev = -Vector3::from(gravity);
    for i in 0..n {
        let j = &robot.joints[i];
        let rt = rot[i].transpose();
        let revolute = j.kind == JointType::Revolute;
        match convention {
            DhConvention::Standard => {
                // joint i about z_{i-1}; expressed in frame i that is R^T e_z
                let z = rt * ez;
                let pstar = rt * pos[i]; // o_{i-1} -> o_i in frame i
                let w_in = rt * w_prev;
                if revolute {
                    w[i] = w_in + qd[i] * z;
                    wd[i] = rt * wd_prev + qdd[i] * z + w_in.cross(&(qd[i] * z));
                    a[i] = rt * a_prev + wd[i].cross(&pstar) + w[i].cross(&w[i].cross(&pstar));
                } else {
                    w[i] = w_in;
                    wd[i] = rt * wd_prev;
                    a[i] = rt * a_prev
                        + qdd[i] * z
                        + 2.0 * w[i].cross(&(qd[i] * z))
                        + wd[i].cross(&pstar)
                        + w[i].cross(&w[i].cross(&pstar));
                }
            }
            DhConvention::Modified => {
                // joint i about z_i at o_i; p = o_{i-1} -> o_i in frame i-1
                let p = pos[i];
                let a_o = a_prev + wd_prev.cross(&p) + w_prev.cross(&w_prev.cross(&p));
                let w_in = rt * w_prev;
                if revolute {
                    w[i] = w_in + qd[i] * ez;
                    wd[i] = rt * wd_prev + qdd[i] * ez + w_in.cross(&(qd[i] * ez));
                    a[i] = rt * a_o;
                } else {
                    w[i] = w_in;
                    wd[i] = rt * wd_prev;
                    a[i] = rt * a_o + 2.0 * w[i].cross(&(qd[i] * ez)) + qdd[i] * ez;
                }
            }
        }
        let r = Vector3::from(j.com);
        let ac = a[i] + wd[i].cross(&r) + w[i].cross(&w[i].cross(&r));
        let inertia: Matrix3<f64> = j.inertia.matrix();
        f_link[i] = j.mass * ac;
        n_link[i] = inertia * wd[i] + w[i].cross(&(inertia * w[i]));
        w_prev = w[i];
        wd_prev = wd[i];
        a_prev = a[i];
    }
    let mut tau = vec![0.0; n];
    let (mut f_next, mut n_next) = (Vector3::zeros(), Vector3::zeros());
    for i in (0..n).rev() {
        let j = &robot.joints[i];
        let r = Vector3::from(j.com);
        // the next link's force and moment in frame i
        let (fn_i, nn_i) = if i + 1 < n {
            (rot[i + 1] * f_next, rot[i + 1] * n_next)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let (f, m, z) = match convention {
            DhConvention::Standard => {
                let pstar = rot[i].transpose() * pos[i];
                let f = fn_i + f_link[i];
                let m = nn_i + pstar.cross(&fn_i) + (pstar + r).cross(&f_link[i]) + n_link[i];
                (f, m, rot[i].transpose() * ez)
            }
            DhConvention::Modified => {
                let p_next = if i + 1 < n { pos[i + 1] } else { Vector3::zeros() };
                let f = fn_i + f_link[i];
                let m = nn_i + p_next.cross(&fn_i) + r.cross(&f_link[i]) + n_link[i];
                (f, m, ez)
            }
        };
        tau[i] = match j.kind {
            JointType::Revolute => m.dot(&z),
            JointType::Prismatic => f.dot(&z),
        } + j.gear * j.gear * j.motor_inertia * qdd[i];
        f_next = f;
        n_next = m;
    }
    tau
}

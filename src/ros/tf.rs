//! A small TF buffer: the latest transform of each frame from `/tf` and `/tf_static`, composed
//! through the tree (e.g. map -> odom -> base_link).

use super::msgs::geometry_msgs::{Quaternion, TransformStamped, Vector3};
use std::collections::HashMap;

/// A rigid transform: rotation then translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    /// Translation.
    pub t: [f64; 3],
    /// Rotation quaternion (x, y, z, w).
    pub q: [f64; 4],
}

impl Rigid {
    /// The identity.
    pub const IDENTITY: Rigid = Rigid {
        t: [0.0; 3],
        q: [0.0, 0.0, 0.0, 1.0],
    };

    /// From a message's translation and rotation (the rotation normalised).
    pub fn from_msg(t: &Vector3, q: &Quaternion) -> Option<Rigid> {
        let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        let all = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
        if !all.iter().all(|v| v.is_finite()) || n < 1e-9 {
            return None;
        }
        Some(Rigid {
            t: [t.x, t.y, t.z],
            q: [q.x / n, q.y / n, q.z / n, q.w / n],
        })
    }

    fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        let [ax, ay, az, aw] = a;
        let [bx, by, bz, bw] = b;
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    }

    /// Applies the rotation to a vector.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let p = [v[0], v[1], v[2], 0.0];
        let qc = [-self.q[0], -self.q[1], -self.q[2], self.q[3]];
        let r = Self::qmul(Self::qmul(self.q, p), qc);
        [r[0], r[1], r[2]]
    }

    /// Maps a point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(p);
        [r[0] + self.t[0], r[1] + self.t[1], r[2] + self.t[2]]
    }

    /// `self * other`: first `other`, then `self`.
    pub fn then(&self, other: &Rigid) -> Rigid {
        Rigid {
            t: self.apply(other.t),
            q: Self::qmul(self.q, other.q),
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Rigid {
        let qc = [-self.q[0], -self.q[1], -self.q[2], self.q[3]];
        let inv = Rigid { t: [0.0; 3], q: qc };
        let t = inv.rotate(self.t);
        Rigid {
            t: [-t[0], -t[1], -t[2]],
            q: qc,
        }
    }

    /// Yaw of the rotation.
    pub fn yaw(&self) -> f64 {
        let [x, y, z, w] = self.q;
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }
}

#[derive(Clone, Debug)]
struct Link {
    parent: String,
    transform: Rigid,
    stamp: f64,
    is_static: bool,
}

/// Why a transform could not be had.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// No transform names this frame.
    #[error("frame '{0}' is unknown to TF")]
    UnknownFrame(String),
    /// The frames are in different trees.
    #[error("frames '{0}' and '{1}' are not connected in TF")]
    NotConnected(String, String),
    /// A dynamic transform on the way is older than the tolerance.
    #[error("transform of '{frame}' is {age:.2} s old (transform_tolerance {tolerance:.2} s)")]
    Stale {
        /// The frame whose transform is old.
        frame: String,
        /// Its age in seconds.
        age: f64,
        /// The tolerance.
        tolerance: f64,
    },
}

/// The latest transform of each child frame.
#[derive(Clone, Debug, Default)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
}

fn strip(frame: &str) -> &str {
    frame.trim_start_matches('/')
}

impl TfBuffer {
    /// Records the transforms of a `/tf` or `/tf_static` message; malformed ones are skipped and
    /// counted in the return value.
    pub fn insert(&mut self, transforms: &[TransformStamped], is_static: bool) -> usize {
        let mut rejected = 0;
        for t in transforms {
            let child = strip(&t.child_frame_id).to_string();
            let parent = strip(&t.header.frame_id).to_string();
            match Rigid::from_msg(&t.transform.translation, &t.transform.rotation) {
                Some(transform) if !child.is_empty() && !parent.is_empty() && child != parent => {
                    self.links.insert(
                        child,
                        Link {
                            parent,
                            transform,
                            stamp: t.header.stamp.as_secs_f64(),
                            is_static,
                        },
                    );
                }
                _ => rejected += 1,
            }
        }
        rejected
    }

    /// Chain from `frame` up to its root: the frame names and the transform root <- frame.
    fn to_root(
        &self,
        frame: &str,
        now: f64,
        tolerance: f64,
    ) -> Result<(Vec<String>, Rigid), TfError> {
        let mut chain = vec![frame.to_string()];
        let mut acc = Rigid::IDENTITY;
        let mut current = frame.to_string();
        while let Some(link) = self.links.get(&current) {
            if !link.is_static && now - link.stamp > tolerance {
                return Err(TfError::Stale {
                    frame: current,
                    age: now - link.stamp,
                    tolerance,
                });
            }
            acc = link.transform.then(&acc);
            current = link.parent.clone();
            if chain.contains(&current) {
                break; // a cycle: stop rather than loop forever
            }
            chain.push(current.clone());
        }
        Ok((chain, acc))
    }

    /// The transform mapping points in `source` to `target`, with dynamic links no older than
    /// `tolerance` seconds at time `now`.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        now: f64,
        tolerance: f64,
    ) -> Result<Rigid, TfError> {
        let (target, source) = (strip(target), strip(source));
        if target == source {
            return Ok(Rigid::IDENTITY);
        }
        let known =
            |f: &str| self.links.contains_key(f) || self.links.values().any(|l| l.parent == f);
        for f in [target, source] {
            if !known(f) {
                return Err(TfError::UnknownFrame(f.to_string()));
            }
        }
        let (s_chain, root_from_source) = self.to_root(source, now, tolerance)?;
        let (t_chain, root_from_target) = self.to_root(target, now, tolerance)?;
        if s_chain.last() != t_chain.last() {
            return Err(TfError::NotConnected(
                target.to_string(),
                source.to_string(),
            ));
        }
        Ok(root_from_target.inverse().then(&root_from_source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msgs::builtin_interfaces::Time;
    use crate::ros::msgs::geometry_msgs::Transform;
    use crate::ros::msgs::std_msgs::Header;

    fn tf(parent: &str, child: &str, x: f64, y: f64, yaw: f64, stamp: f64) -> TransformStamped {
        TransformStamped {
            header: Header {
                stamp: Time::from_secs_f64(stamp),
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 { x, y, z: 0.0 },
                rotation: Quaternion::from_yaw(yaw),
            },
        }
    }

    #[test]
    fn chains_compose_through_the_tree() {
        let mut b = TfBuffer::default();
        b.insert(
            &[tf(
                "map",
                "odom",
                1.0,
                2.0,
                std::f64::consts::FRAC_PI_2,
                0.0,
            )],
            true,
        );
        b.insert(&[tf("odom", "base_link", 1.0, 0.0, 0.0, 10.0)], false);
        let t = b.lookup("map", "base_link", 10.1, 0.5).unwrap();
        let p = t.apply([0.0; 3]);
        // odom is rotated by 90 degrees, so base_link's +1 x in odom is +1 y in map.
        assert!(
            (p[0] - 1.0).abs() < 1e-9 && (p[1] - 3.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!((t.yaw() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        let back = b.lookup("base_link", "map", 10.1, 0.5).unwrap().apply(p);
        assert!(back.iter().all(|v| v.abs() < 1e-9), "{back:?}");
    }

    #[test]
    fn stale_unknown_and_disconnected_frames_are_errors() {
        let mut b = TfBuffer::default();
        b.insert(&[tf("map", "odom", 0.0, 0.0, 0.0, 0.0)], true);
        b.insert(&[tf("odom", "base_link", 0.0, 0.0, 0.0, 1.0)], false);
        b.insert(&[tf("world", "camera", 0.0, 0.0, 0.0, 1.0)], true);
        assert!(matches!(
            b.lookup("map", "base_link", 5.0, 0.5),
            Err(TfError::Stale { .. })
        ));
        assert!(matches!(
            b.lookup("map", "nope", 1.0, 0.5),
            Err(TfError::UnknownFrame(_))
        ));
        assert!(matches!(
            b.lookup("map", "camera", 1.0, 0.5),
            Err(TfError::NotConnected(..))
        ));
        let mut bad = tf("map", "x", f64::NAN, 0.0, 0.0, 0.0);
        assert_eq!(b.insert(std::slice::from_mut(&mut bad), false), 1);
    }
}

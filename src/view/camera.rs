//! The lecture's camera on the host, in f64: the basis the uniform block carries
//! and the same ray directions `getRayDir` computes on the GPU.
#![forbid(unsafe_code)]

use glam::DVec3;

use crate::error::{Error, Result};

/// How the viewing plane is placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lens {
    /// The lecture's `iPlaneDist`: distance from the eye to the plane on which the
    /// picture spans −1..1 vertically.
    PlaneDist(f64),
    /// Vertical field of view in degrees; `iPlaneDist = 1 / tan(fov / 2)`.
    FovY(f64),
}

/// A camera: eye position, a point it looks at, an up vector and a lens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub origin: DVec3,
    /// The point at the centre of the picture.
    pub look_at: DVec3,
    /// Roughly up; made orthogonal to the view direction.
    pub up: DVec3,
    /// Viewing-plane placement.
    pub lens: Lens,
}

/// The orthonormal basis the shader gets, as the lecture names it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// `iRayOrigin`.
    pub origin: DVec3,
    /// `iRayDir`, unit length.
    pub dir: DVec3,
    /// `iRayUp`, unit length, orthogonal to `dir`.
    pub up: DVec3,
    /// `normalize(cross(dir, up))`: the picture's right.
    pub side: DVec3,
    /// `iPlaneDist`.
    pub plane_dist: f64,
}

impl From<&crate::scene::model::CameraSpec> for Camera {
    /// A scene file's camera: eye, look-at point, up and vertical field of view.
    fn from(c: &crate::scene::model::CameraSpec) -> Self {
        Self {
            origin: DVec3::from_array(c.eye),
            look_at: DVec3::from_array(c.look_at),
            up: DVec3::from_array(c.up),
            lens: Lens::FovY(c.fov),
        }
    }
}

impl Camera {
    /// A camera with a vertical field of view in degrees.
    #[must_use]
    pub fn looking_at(origin: DVec3, look_at: DVec3, up: DVec3, fov_y_degrees: f64) -> Self {
        Self { origin, look_at, up, lens: Lens::FovY(fov_y_degrees) }
    }

    /// The basis for the shader.
    ///
    /// # Errors
    /// [`Error::BadCamera`] for non-finite values, an eye at the look-at point, an up
    /// vector parallel to the view direction, or a lens outside its range.
    pub fn basis(&self) -> Result<CameraBasis> {
        let finite = self.origin.is_finite() && self.look_at.is_finite() && self.up.is_finite();
        if !finite {
            return Err(Error::BadCamera("camera position, look-at point and up must be finite".into()));
        }
        let Some(dir) = (self.look_at - self.origin).try_normalize() else {
            return Err(Error::BadCamera("the camera looks at its own position".into()));
        };
        let Some(up_len) = self.up.try_normalize() else {
            return Err(Error::BadCamera("the up vector is zero".into()));
        };
        let along = up_len.dot(dir);
        let Some(up) = (up_len - dir * along).try_normalize().filter(|_| along.abs() < 1.0 - 1e-9) else {
            return Err(Error::BadCamera(format!(
                "the up vector {:?} is parallel to the view direction {:?}",
                self.up.to_array(),
                dir.to_array()
            )));
        };
        let plane_dist = match self.lens {
            Lens::PlaneDist(d) if d.is_finite() && d > 0.0 => d,
            Lens::PlaneDist(d) => {
                return Err(Error::BadCamera(format!("plane distance {d} must be positive and finite")));
            }
            Lens::FovY(f) if f.is_finite() && f > 0.0 && f < 180.0 => 1.0 / (f.to_radians() / 2.0).tan(),
            Lens::FovY(f) => {
                return Err(Error::BadCamera(format!(
                    "field of view {f}° must lie strictly between 0 and 180"
                )));
            }
        };
        let side = dir.cross(up).normalize();
        Ok(CameraBasis { origin: self.origin, dir, up, side, plane_dist })
    }

    /// The camera moved `turns` of a full turn about the line through
    /// `look_at` along `up` (right-handed: with y up a quarter turn takes +z to +x): a turntable's
    /// frame. Look-at point, up vector and lens stay.
    #[must_use]
    pub fn orbit(&self, turns: f64) -> Self {
        let axis = self.up.try_normalize().unwrap_or(DVec3::Y);
        let turned =
            glam::DQuat::from_axis_angle(axis, turns * std::f64::consts::TAU) * (self.origin - self.look_at);
        Self { origin: self.look_at + turned, ..*self }
    }

    /// The camera turned `yaw` radians about the line through `look_at` along
    /// `up` and `pitch` radians over it (positive: the eye rises), the
    /// elevation kept within 1° of the poles so the view never lines up with
    /// `up`: a drag in an orbit view.
    #[must_use]
    pub fn orbited(&self, yaw: f64, pitch: f64) -> Self {
        let up = self.up.try_normalize().unwrap_or(DVec3::Y);
        let offset = self.origin - self.look_at;
        let limit = 89f64.to_radians();
        let elevation = (offset.dot(up) / offset.length().max(1e-300)).clamp(-1.0, 1.0).asin();
        let pitch = (elevation + pitch).clamp(-limit, limit) - elevation;
        let side = up.cross(offset).try_normalize().unwrap_or(DVec3::X);
        let turn = glam::DQuat::from_axis_angle(up, yaw) * glam::DQuat::from_axis_angle(side, -pitch);
        Self { origin: self.look_at + turn * offset, ..*self }
    }

    /// The eye moved toward `look_at` to `factor` times its distance (a wheel
    /// step in an orbit view); the distance stays at least 1e-6.
    #[must_use]
    pub fn dollied(&self, factor: f64) -> Self {
        let offset = self.origin - self.look_at;
        let length = offset.length();
        let to = (length * factor).max(1e-6);
        Self { origin: self.look_at + offset * (to / length.max(1e-300)), ..*self }
    }

    /// Eye and look-at point moved together across the picture by `right` and
    /// `up` times their distance (a pan).
    ///
    /// # Errors
    /// As [`Camera::basis`].
    pub fn panned(&self, right: f64, up: f64) -> Result<Self> {
        let b = self.basis()?;
        let shift = (b.side * right + b.up * up) * (self.look_at - self.origin).length();
        Ok(Self { origin: self.origin + shift, look_at: self.look_at + shift, ..*self })
    }
}

impl CameraBasis {
    /// Width of a pixel's cone per unit of distance for a picture `height` pixels
    /// high: the picture spans 2 units at plane distance `plane_dist`.
    #[must_use]
    pub fn pixel_cone(&self, height: u32) -> f64 {
        2.0 / (f64::from(height) * self.plane_dist)
    }

    /// The lecture's `getRayDir` for pixel (x, y) of a `width`×`height` picture,
    /// row 0 at the top, sampled at the pixel centre: the f64 twin of camera.glsl.
    #[must_use]
    pub fn ray_dir(&self, width: u32, height: u32, x: u32, y: u32) -> DVec3 {
        let (w, h) = (f64::from(width), f64::from(height));
        let tex = ((f64::from(x) + 0.5) / w, 1.0 - (f64::from(y) + 0.5) / h);
        let px = (2.0 * tex.0 - 1.0) * w / h;
        let py = 2.0 * tex.1 - 1.0;
        (px * self.side + py * self.up + self.plane_dist * self.dir).normalize()
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {

    #[test]
    fn orbit_view_moves_keep_what_they_should() {
        let c = Camera::looking_at(DVec3::new(0.0, 2.0, 6.0), DVec3::new(0.0, 0.5, 0.0), DVec3::Y, 40.0);
        let dist = |c: &Camera| (c.origin - c.look_at).length();
        // Yaw alone is a turntable turn.
        let yawed = c.orbited(std::f64::consts::FRAC_PI_2, 0.0);
        assert!((yawed.origin - c.orbit(0.25).origin).length() < 1e-12);
        // Pitch raises the eye, keeps the distance, and stops short of the pole.
        let up = c.orbited(0.0, 0.2);
        assert!(up.origin.y > c.origin.y && (dist(&up) - dist(&c)).abs() < 1e-12);
        let top = c.orbited(0.0, 10.0);
        let elevation = ((top.origin - top.look_at).normalize().dot(DVec3::Y)).asin().to_degrees();
        assert!((elevation - 89.0).abs() < 1e-9, "{elevation}");
        assert!(top.basis().is_ok(), "the view never lines up with up");
        // Dolly halves the distance along the same line; pan moves both points alike.
        let near = c.dollied(0.5);
        assert!((dist(&near) - dist(&c) / 2.0).abs() < 1e-12);
        assert!(
            ((near.origin - near.look_at).normalize() - (c.origin - c.look_at).normalize()).length() < 1e-12
        );
        let moved = c.panned(0.1, 0.0).expect("basis");
        assert!(((moved.origin - c.origin) - (moved.look_at - c.look_at)).length() < 1e-12);
        assert!(((moved.origin - c.origin).length() - 0.1 * dist(&c)).abs() < 1e-12);
        assert!((moved.origin - c.origin).dot(DVec3::X) > 0.0, "right is +x looking down -z");
    }

    #[test]
    fn an_orbit_turns_the_eye_about_the_up_axis_through_the_look_at_point() {
        let c = Camera::looking_at(DVec3::new(3.0, 2.0, 5.0), DVec3::new(1.0, 0.5, 0.0), DVec3::Y, 40.0);
        let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-12;
        assert!(close(c.orbit(1.0).origin, c.origin) && close(c.orbit(0.0).origin, c.origin));
        // Half a turn: the eye mirrored through the axis, at its height.
        assert!(close(c.orbit(0.5).origin, DVec3::new(-1.0, 2.0, -5.0)), "{:?}", c.orbit(0.5).origin);
        // A quarter turn takes +z to +x.
        assert!(close(c.orbit(0.25).origin, DVec3::new(6.0, 2.0, -2.0)), "{:?}", c.orbit(0.25).origin);
        for k in 0..8 {
            let o = c.orbit(f64::from(k) / 8.0);
            assert!(((o.origin - o.look_at).length() - (c.origin - c.look_at).length()).abs() < 1e-12);
            assert_eq!((o.look_at, o.up, o.lens), (c.look_at, c.up, c.lens));
        }
    }

    use super::*;

    #[test]
    fn up_is_made_orthogonal() {
        let cam = Camera::looking_at(DVec3::new(0.0, 3.0, 9.0), DVec3::ZERO, DVec3::Y, 45.0);
        let b = cam.basis().expect("valid camera");
        assert!(b.dir.dot(b.up).abs() < 1e-12);
        assert!((b.up.length() - 1.0).abs() < 1e-12);
        assert!(b.up.y > 0.9);
        assert!((b.plane_dist - 1.0 / 22.5_f64.to_radians().tan()).abs() < 1e-12);
    }

    #[test]
    fn parallel_up_is_an_error_not_nan() {
        let cam = Camera::looking_at(DVec3::new(0.0, 5.0, 0.0), DVec3::ZERO, DVec3::Y, 45.0);
        let err = cam.basis().expect_err("parallel up");
        assert!(err.to_string().contains("parallel"), "{err}");
    }

    #[test]
    fn bad_lens_and_nan_are_errors() {
        let mut cam = Camera::looking_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 180.0);
        assert!(cam.basis().is_err());
        cam.lens = Lens::PlaneDist(-1.0);
        assert!(cam.basis().is_err());
        cam.lens = Lens::FovY(45.0);
        cam.origin.x = f64::NAN;
        assert!(cam.basis().is_err());
    }

    #[test]
    fn centre_and_corners() {
        let cam =
            Camera { origin: DVec3::ZERO, look_at: -DVec3::Z, up: DVec3::Y, lens: Lens::PlaneDist(1.0) };
        let b = cam.basis().expect("valid camera");
        assert!((b.side - DVec3::X).length() < 1e-12, "right-handed: side is +x");
        // 2x2 picture: pixel (1, 0) is the top-right one, at texCoord (0.75, 0.75).
        let d = b.ray_dir(2, 2, 1, 0);
        let expected = DVec3::new(0.5, 0.5, -1.0).normalize();
        assert!((d - expected).length() < 1e-12, "{d:?}");
    }
}

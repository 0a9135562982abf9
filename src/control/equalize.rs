//! Drive equalization, Eqs 4.1–4.3 of the thesis (GenRad 2514), line by line:
//!
//! C^E_i = (1 − 1/P) C^E_{i−1} + C_i / P, with C^E_1 = C_1;
//! D_i = D^E_{i−1} · R / C^E_i;
//! D^E_i = (1 − 1/P) D^E_{i−1} + D_i / P, with D^E_0 = the first drive sent.
//!
//! Without fast initial equalization the first drive is R, which is the thesis's D^E_0 = R. With
//! it, the first drive is R/|H|² from the pre-test, and D^E_0 is that drive (so that D^E and C^E
//! describe the same signals). The drive sent in loop i + 1 is the latest D_i.
//!
//! At a level step by a factor g (power), D^E and D are scaled by g and C^E restarts from the
//! first loop at the new level (C^E_1 = C_1), so the controller's display and its tolerance
//! checks describe the new level only.

/// The equalizer's state: exponentially averaged control and drive spectra, the latest drive.
#[derive(Debug, Clone, PartialEq)]
pub struct Equalizer {
    p: f64,
    ce: Option<Vec<f64>>,
    de: Vec<f64>,
    d: Vec<f64>,
}

impl Equalizer {
    /// Start with drive `d0` (also D^E_0) and discount `p` = 2^θ.
    pub fn new(d0: Vec<f64>, p: f64) -> Self {
        Equalizer {
            p,
            ce: None,
            de: d0.clone(),
            d: d0,
        }
    }

    /// The drive to send next.
    pub fn drive(&self) -> &[f64] {
        &self.d
    }

    /// The exponentially averaged control spectrum C^E (None before the first loop at a level).
    pub fn control_avg(&self) -> Option<&[f64]> {
        self.ce.as_deref()
    }

    /// Feed the control spectrum C_i measured with the current drive and the reference R (at the
    /// current level); updates C^E, D and D^E. Lines where C^E is zero keep their drive.
    pub fn update(&mut self, c: &[f64], r: &[f64]) {
        let w = 1.0 / self.p;
        let ce = match self.ce.take() {
            None => c.to_vec(),
            Some(mut ce) => {
                for (e, &ci) in ce.iter_mut().zip(c) {
                    *e = (1.0 - w) * *e + w * ci;
                }
                ce
            }
        };
        for k in 0..self.d.len() {
            if ce[k] > 0.0 {
                self.d[k] = self.de[k] * r[k] / ce[k];
            }
            self.de[k] = (1.0 - w) * self.de[k] + w * self.d[k];
        }
        self.ce = Some(ce);
    }

    /// Only record the control spectrum (open loop: the drive is held).
    pub fn observe(&mut self, c: &[f64]) {
        let w = 1.0 / self.p;
        self.ce = Some(match self.ce.take() {
            None => c.to_vec(),
            Some(mut ce) => {
                for (e, &ci) in ce.iter_mut().zip(c) {
                    *e = (1.0 - w) * *e + w * ci;
                }
                ce
            }
        });
    }

    /// Step the level by a power factor `g`.
    pub fn scale_level(&mut self, g: f64) {
        for v in self.d.iter_mut().chain(self.de.iter_mut()) {
            *v *= g;
        }
        self.ce = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a noise-free linear plant C = G·D the update converges in one loop from D = R
    /// (D_1 = R·R/(G·R) = R/G) and stays there, since C^E = G·D^E at every loop.
    #[test]
    fn linear_plant_converges_in_one_loop() {
        let g = [0.5, 2.0, 10.0, 1e-3];
        let r = [1.0, 1.0, 2.0, 0.5];
        let mut eq = Equalizer::new(r.to_vec(), 8.0);
        for _ in 0..5 {
            let c: Vec<f64> = eq.drive().iter().zip(&g).map(|(d, g)| d * g).collect();
            eq.update(&c, &r);
            for k in 0..4 {
                let want = r[k] / g[k];
                assert!((eq.drive()[k] - want).abs() <= 1e-12 * want, "line {k}");
            }
        }
    }

    /// Exponential averaging: a constant input reaches C^E = C after the first loop, and a step
    /// is followed with weight 1/P per loop.
    #[test]
    fn exponential_average_weights() {
        let mut eq = Equalizer::new(vec![1.0], 8.0);
        eq.observe(&[1.0]);
        assert_eq!(eq.control_avg().unwrap()[0], 1.0);
        eq.observe(&[9.0]);
        assert!((eq.control_avg().unwrap()[0] - 2.0).abs() < 1e-15);
        eq.scale_level(2.0);
        assert!(eq.control_avg().is_none());
        assert_eq!(eq.drive()[0], 2.0);
    }
}

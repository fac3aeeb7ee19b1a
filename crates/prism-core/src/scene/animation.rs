use glam::DMat4;

/// A key-frame file (`.key`): `frames` matrices for each of the named
/// degrees of freedom, looping over `duration` seconds (docs/formats.md 8).
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The names of the degrees of freedom, in file order.
    pub parameters: Vec<String>,
    /// Seconds one loop of the frames takes.
    pub duration: f64,
    /// Number of key frames.
    pub frames: usize,
    /// Frame-major: all parameters of frame 0, then frame 1, ...
    pub matrices: Vec<DMat4>,
}

impl Animation {
    /// Bytes held by the matrices (from their capacity).
    pub fn memory_bytes(&self) -> usize {
        self.matrices.capacity() * std::mem::size_of::<DMat4>()
    }

    /// Index of a parameter by name, ignoring case as the a2 reader does.
    pub fn parameter(&self, name: &str) -> Option<usize> {
        self.parameters
            .iter()
            .position(|p| p.eq_ignore_ascii_case(name))
    }

    /// The matrix of `parameter` at `time` seconds: the time loops over the
    /// duration and the two nearest frames are blended linearly.
    pub fn matrix(&self, parameter: usize, time: f64) -> DMat4 {
        let n = self.parameters.len();
        if self.frames == 0 || n == 0 || parameter >= n {
            return DMat4::IDENTITY;
        }
        let t = if self.duration > 0.0 {
            let x = time / self.duration;
            x - x.floor()
        } else {
            0.0
        };
        let pos = t * self.frames as f64;
        let f0 = (pos.floor() as usize).min(self.frames - 1);
        let f1 = (f0 + 1) % self.frames;
        let s = pos - f0 as f64;
        let a = self.matrices[f0 * n + parameter];
        let b = self.matrices[f1 * n + parameter];
        a * (1.0 - s) + b * s
    }
}

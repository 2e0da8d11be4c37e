//! The four decoupled control channels (MODEL.md §4): roll, pitch, yaw and
//! altitude, each's name, symbol and state index, spelled once; and which
//! of them saturated over a tick.

use core::fmt;

use nalgebra::Vector4;

use crate::state::State;
use crate::Real;

/// One of the four decoupled control channels of the paper (§4 of MODEL.md):
/// the one place a channel's name, symbol and state index are spelled.
///
/// ```
/// use safb_core::{Channel, State};
/// let x = State::<f64>::from_paper_array([0.1, 0.0, 0.2, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
/// assert_eq!(Channel::Pitch.symbol(), "θ");
/// assert_eq!(x.to_paper_array()[Channel::Pitch.paper_index()], 0.2); // x3 = θ
/// assert_eq!(Channel::Altitude.value(&x), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Channel {
    /// Roll φ, actuated by U2.
    Roll,
    /// Pitch θ, actuated by U3.
    Pitch,
    /// Yaw ψ, actuated by U4.
    Yaw,
    /// Altitude z, actuated by U1.
    Altitude,
}

impl Channel {
    /// The four channels in the order roll, pitch, yaw, altitude.
    pub const ALL: [Channel; 4] = [Channel::Roll, Channel::Pitch, Channel::Yaw, Channel::Altitude];

    /// The first channel, in [`ALL`](Self::ALL)'s order, whose flag in
    /// `flags` (one per channel, in that order) is false; altitude when none is.
    pub(crate) fn first_without(flags: [bool; 4]) -> Channel {
        Self::ALL.into_iter().zip(flags).find(|(_, ok)| !ok).map_or(Channel::Altitude, |(c, _)| c)
    }

    /// The channel's lowercase name: `"roll"`, `"pitch"`, `"yaw"`, `"altitude"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Channel::Roll => "roll",
            Channel::Pitch => "pitch",
            Channel::Yaw => "yaw",
            Channel::Altitude => "altitude",
        }
    }

    /// The regulated quantity's symbol: `"φ"`, `"θ"`, `"ψ"`, `"z"`.
    #[must_use]
    pub const fn symbol(self) -> &'static str {
        match self {
            Channel::Roll => "φ",
            Channel::Pitch => "θ",
            Channel::Yaw => "ψ",
            Channel::Altitude => "z",
        }
    }

    /// The symbol spelled in ASCII, as CSV columns and Python use it:
    /// `"phi"`, `"theta"`, `"psi"`, `"z"`.
    #[must_use]
    pub const fn ascii_symbol(self) -> &'static str {
        match self {
            Channel::Roll => "phi",
            Channel::Pitch => "theta",
            Channel::Yaw => "psi",
            Channel::Altitude => "z",
        }
    }

    /// The regulated quantity's 0-based index in the paper's state order
    /// x1…x12 ([`State::to_paper_array`]): φ = x1 → 0, θ = x3 → 2,
    /// ψ = x5 → 4, z = x7 → 6.
    #[must_use]
    pub const fn paper_index(self) -> usize {
        match self {
            Channel::Roll => 0,
            Channel::Pitch => 2,
            Channel::Yaw => 4,
            Channel::Altitude => 6,
        }
    }

    /// The regulated quantity of a state: φ, θ, ψ \[rad\] or z \[m\].
    pub fn value<T: Real>(self, x: &State<T>) -> T {
        let mut x = *x;
        *self.value_mut(&mut x)
    }

    /// The regulated quantity of a state, to write.
    pub fn value_mut<T: Real>(self, x: &mut State<T>) -> &mut T {
        match self {
            Channel::Roll => &mut x.attitude.x,
            Channel::Pitch => &mut x.attitude.y,
            Channel::Yaw => &mut x.attitude.z,
            Channel::Altitude => &mut x.position.z,
        }
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which channels' actuators saturated over a tick (MODEL.md §6.2), from
/// which rotors the clip touched: rotors 2 and 4 make the roll force,
/// 1 and 3 the pitch force, every rotor the thrust and the yaw moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[allow(clippy::struct_excessive_bools)] // one flag per channel, read one at a time
pub struct Saturation {
    /// U1 (a rotor clipped).
    pub thrust: bool,
    /// U2 (rotor 2 or 4 clipped).
    pub roll: bool,
    /// U3 (rotor 1 or 3 clipped).
    pub pitch: bool,
    /// U4 (a rotor clipped).
    pub yaw: bool,
}

impl Saturation {
    /// None saturated.
    pub const NONE: Saturation = Saturation { thrust: false, roll: false, pitch: false, yaw: false };

    /// From the squared speeds commanded and those the rotors delivered.
    pub fn of_rotors<T: Real>(commanded: &Vector4<T>, delivered: &Vector4<T>) -> Self {
        let [c1, c2, c3, c4] = [commanded.x != delivered.x, commanded.y != delivered.y, commanded.z != delivered.z, {
            commanded.w != delivered.w
        }];
        let any = c1 | c2 | c3 | c4;
        Self { thrust: any, roll: c2 | c4, pitch: c1 | c3, yaw: any }
    }

    /// Whether any channel saturated.
    #[must_use]
    pub fn any(&self) -> bool {
        self.thrust | self.roll | self.pitch | self.yaw
    }
}

//! What a column of a recording holds ([`Quantity`]), the frame a vector
//! component is written in ([`Frame`]), and how the fields of a line are
//! separated ([`Delimiter`]).

use super::units::Dimension;

/// How the fields of a line are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// Exactly one tab between fields (`Data.txt`).
    Tab,
    /// One comma between fields.
    Comma,
    /// One semicolon between fields.
    Semicolon,
    /// Any run of spaces and tabs.
    Whitespace,
}

impl Delimiter {
    /// The name used in a column map.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Tab => "tab",
            Delimiter::Comma => "comma",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Whitespace => "whitespace",
        }
    }

    /// Look a delimiter up by its name.
    pub fn from_name(name: &str) -> Option<Delimiter> {
        [
            Delimiter::Tab,
            Delimiter::Comma,
            Delimiter::Semicolon,
            Delimiter::Whitespace,
        ]
        .into_iter()
        .find(|d| d.name() == name)
    }

    /// The byte that separates fields (for `Whitespace`, the one the writer
    /// uses).
    pub fn byte(self) -> u8 {
        match self {
            Delimiter::Tab | Delimiter::Whitespace => b'\t',
            Delimiter::Comma => b',',
            Delimiter::Semicolon => b';',
        }
    }
}

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Time stamp.
    Time,
    /// Base (link 0 origin) x in the Table frame.
    BaseX,
    /// Base y in the Table frame.
    BaseY,
    /// Base attitude θ.
    Theta,
    /// Gyro rate (θ̇ in the link 0 frame).
    GyroRate,
    /// Accelerometer x.
    AccelX,
    /// Accelerometer y.
    AccelY,
    /// Total thruster force.
    Thrust,
    /// Joint angle q_k.
    JointAngle,
    /// Reported joint rate.
    JointRate,
    /// Motor current.
    Current,
    /// Base force, x component (a commanded or measured wrench on the
    /// base, acting at the link 0 origin).
    BaseForceX,
    /// Base force, y component.
    BaseForceY,
    /// Base torque about +z (up).
    BaseTorque,
    /// A joint's commanded quantity; what it is (an angle, a rate, a
    /// current, a torque…) comes from the map's `[command]` table and, per
    /// line, from the `command_mode` column.
    JointCommand,
    /// The control mode of a line: which meaning the joint commands have.
    CommandMode,
}

/// Every quantity, in `Recording` order.
pub(crate) const ALL_QUANTITIES: [Quantity; 16] = [
    Quantity::Time,
    Quantity::BaseX,
    Quantity::BaseY,
    Quantity::Theta,
    Quantity::GyroRate,
    Quantity::AccelX,
    Quantity::AccelY,
    Quantity::Thrust,
    Quantity::JointAngle,
    Quantity::JointRate,
    Quantity::Current,
    Quantity::BaseForceX,
    Quantity::BaseForceY,
    Quantity::BaseTorque,
    Quantity::JointCommand,
    Quantity::CommandMode,
];

impl Quantity {
    /// The name used in a column map.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Time => "time",
            Quantity::BaseX => "base_x",
            Quantity::BaseY => "base_y",
            Quantity::Theta => "theta",
            Quantity::GyroRate => "gyro_rate",
            Quantity::AccelX => "accel_x",
            Quantity::AccelY => "accel_y",
            Quantity::Thrust => "thrust",
            Quantity::JointAngle => "joint_angle",
            Quantity::JointRate => "joint_rate",
            Quantity::Current => "current",
            Quantity::BaseForceX => "base_force_x",
            Quantity::BaseForceY => "base_force_y",
            Quantity::BaseTorque => "base_torque",
            Quantity::JointCommand => "joint_command",
            Quantity::CommandMode => "command_mode",
        }
    }

    /// Look a quantity up by its name.
    pub fn from_name(name: &str) -> Option<Quantity> {
        ALL_QUANTITIES.into_iter().find(|q| q.name() == name)
    }

    /// The quantity's physical dimension; `None` for the joint commands
    /// (whose unit comes from their mode, `[command]`) and the mode column
    /// (a code).
    pub fn dimension(self) -> Option<Dimension> {
        Some(match self {
            Quantity::Time => Dimension::Time,
            Quantity::BaseX | Quantity::BaseY => Dimension::Length,
            Quantity::Theta | Quantity::JointAngle => Dimension::Angle,
            Quantity::GyroRate | Quantity::JointRate => Dimension::Rate,
            Quantity::AccelX | Quantity::AccelY => Dimension::Acceleration,
            Quantity::Thrust | Quantity::BaseForceX | Quantity::BaseForceY => Dimension::Force,
            Quantity::BaseTorque => Dimension::Torque,
            Quantity::Current => Dimension::Current,
            Quantity::JointCommand | Quantity::CommandMode => return None,
        })
    }

    /// True for the quantities that exist once per joint.
    pub fn per_joint(self) -> bool {
        matches!(
            self,
            Quantity::JointAngle | Quantity::JointRate | Quantity::Current | Quantity::JointCommand
        )
    }

    /// True for the vision (ARToolkit) quantities, the only ones that may be
    /// missing (a dropout blanks all three).
    pub fn is_vision(self) -> bool {
        matches!(self, Quantity::BaseX | Quantity::BaseY | Quantity::Theta)
    }

    /// True for the quantities that may be left out of a map: `thrust` and
    /// `joint_rate` then read as 0.0; `current` is then not recorded
    /// ([`Recording::current_recorded`](super::Recording::current_recorded));
    /// the base wrench and the joint commands are then absent.
    pub fn optional(self) -> bool {
        matches!(
            self,
            Quantity::Thrust
                | Quantity::JointRate
                | Quantity::Current
                | Quantity::BaseForceX
                | Quantity::BaseForceY
                | Quantity::BaseTorque
                | Quantity::JointCommand
                | Quantity::CommandMode
        )
    }

    /// True when a `frame` key is meaningful for this quantity.
    pub fn has_frame(self) -> bool {
        matches!(
            self,
            Quantity::GyroRate | Quantity::AccelX | Quantity::AccelY | Quantity::BaseForceX | Quantity::BaseForceY
        )
    }

    /// True for the base force components, written in the Table frame or
    /// in link 0's (`frame = "table"` or `"link0"`).
    pub fn is_base_force(self) -> bool {
        matches!(self, Quantity::BaseForceX | Quantity::BaseForceY)
    }

    /// True when the IMU frame's value is the negated link-0 value (IMU
    /// y = −link 0 y, IMU z = −link 0 z).
    pub fn imu_negates(self) -> bool {
        matches!(self, Quantity::GyroRate | Quantity::AccelY)
    }
}

/// The frame a vector component is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// Link 0's axes (z up): the conventions' frame for everything in a
    /// [`Recording`](super::Recording).
    Link0,
    /// The IMU's axes: x along link 0 x, z into the floor.
    Imu,
    /// The Table frame (inertial, z up): only for the base force, which a
    /// [`Recording`](super::Recording) keeps in this frame.
    Table,
}

impl Frame {
    /// The name used in a column map.
    pub fn name(self) -> &'static str {
        match self {
            Frame::Link0 => "link0",
            Frame::Imu => "imu",
            Frame::Table => "table",
        }
    }
}

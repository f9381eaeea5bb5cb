//! The supported Velodyne models: beam geometry and firing timing.
//!
//! Every figure here comes from the Velodyne user manuals (VLP-16 63-9243 Rev D, VLP-32C
//! 63-9325 Rev C, HDL-32E user's manual appendix E) and matches the calibration files Velodyne
//! ships (`VLP16db.yaml`, `32db.yaml`, `VeloView-VLP-32C.yaml` in ros-drivers/velodyne). A packet
//! does not say which laser it came from: a data point's place in its block does, so these tables
//! are indexed by that place (the laser id).

use robotx_msgs::LidarModel;

/// A supported sensor. The product byte of a packet is not trusted to choose it (the sample
/// captures carry 0x21 whatever the model): the configuration names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VelodyneModel {
    /// VLP-16 (Puck, and Puck LITE, which shares its product id and angles).
    Vlp16,
    /// VLP-32C (Ultra Puck).
    Vlp32c,
    /// HDL-32E.
    Hdl32e,
}

/// Geometry and timing of one model.
#[derive(Debug)]
pub struct ModelSpec {
    /// Name, as Velodyne writes it.
    pub name: &'static str,
    /// Product id (factory byte 2 of a data packet).
    pub product_id: u8,
    /// Lasers (beams).
    pub lasers: usize,
    /// Elevation of each laser id above the horizontal, degrees.
    pub elevation_deg: &'static [f32],
    /// Horizontal offset of each laser id from the block azimuth, degrees, clockwise seen from
    /// above (the VLP-32C manual's δ of table 9-2; zero for the others).
    pub azimuth_offset_deg: &'static [f32],
    /// Vertical offset of each laser's origin, m, added to z (the VLP-16 manual's "vertical
    /// correction"; zero for the others).
    pub vertical_offset_m: &'static [f32],
    /// Metres per distance unit: 2 mm (VLP-16, HDL-32E) or 4 mm (VLP-32C).
    pub distance_resolution_m: f32,
    /// Firing sequences (all lasers once) per data block: 2 for the 16-laser VLP-16, else 1.
    pub sequences_per_block: usize,
    /// Lasers fired at once: the VLP-32C fires pairs (laser ids 2k and 2k+1), the others one.
    pub lasers_per_firing: usize,
    /// Time between firings inside a sequence, us.
    pub firing_interval_us: f64,
    /// Duration of one firing sequence including the recharge, us.
    pub sequence_period_us: f64,
    /// True when the packet timestamp marks the packet's last firing (HDL-32E: "timestamp is
    /// recorded at the end of packet creation"); false when it marks the first (VLP-16, VLP-32C).
    pub timestamp_at_last_firing: bool,
}

/// VLP-16 elevations by laser id, degrees (manual table 9-1).
const VLP16_ELEVATION: [f32; 16] = [-15., 1., -13., 3., -11., 5., -9., 7., -7., 9., -5., 11., -3., 13., -1., 15.];
/// VLP-16 vertical corrections by laser id, m (manual table 9-1, given there in mm).
const VLP16_VERTICAL: [f32; 16] = [
    0.0112, -0.0007, 0.0097, -0.0022, 0.0081, -0.0037, 0.0066, -0.0051, 0.0051, -0.0066, 0.0037, -0.0081, 0.0022,
    -0.0097, 0.0007, -0.0112,
];
const ZERO16: [f32; 16] = [0.0; 16];

/// VLP-32C elevations by laser id, degrees (manual table 9-2).
const VLP32C_ELEVATION: [f32; 32] = [
    -25., -1., -1.667, -15.639, -11.31, 0., -0.667, -8.843, -7.254, 0.333, -0.333, -6.148, -5.333, 1.333, 0.667, -4.,
    -4.667, 1.667, 1., -3.667, -3.333, 3.333, 2.333, -2.667, -3., 7., 4.667, -2.333, -2., 15., 10.333, -1.333,
];
/// VLP-32C azimuth offsets δ by laser id, degrees (manual table 9-2).
const VLP32C_AZIMUTH: [f32; 32] = [
    1.4, -4.2, 1.4, -1.4, 1.4, -1.4, 4.2, -1.4, 1.4, -4.2, 1.4, -1.4, 4.2, -1.4, 4.2, -1.4, 1.4, -4.2, 1.4, -4.2, 4.2,
    -1.4, 1.4, -1.4, 1.4, -1.4, 1.4, -4.2, 4.2, -1.4, 1.4, -1.4,
];
const ZERO32: [f32; 32] = [0.0; 32];

/// HDL-32E elevations by laser id (DSR #), degrees (manual "laser firing sequence" table; the
/// calibration file's -6.67 and -26.67 where the table prints -6.66 and -26.66).
const HDL32E_ELEVATION: [f32; 32] = [
    -30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33, -25.33, -4.00, -24.00, -2.67, -22.67, -1.33, -21.33,
    0.00, -20.00, 1.33, -18.67, 2.67, -17.33, 4.00, -16.00, 5.33, -14.67, 6.67, -13.33, 8.00, -12.00, 9.33, -10.67,
    10.67,
];

static VLP16: ModelSpec = ModelSpec {
    name: "VLP-16",
    product_id: 0x22,
    lasers: 16,
    elevation_deg: &VLP16_ELEVATION,
    azimuth_offset_deg: &ZERO16,
    vertical_offset_m: &VLP16_VERTICAL,
    distance_resolution_m: 0.002,
    sequences_per_block: 2,
    lasers_per_firing: 1,
    // 16 firings of 2.304 us and an 18.43 us recharge: 55.296 us.
    firing_interval_us: 2.304,
    sequence_period_us: 55.296,
    timestamp_at_last_firing: false,
};

static VLP32C: ModelSpec = ModelSpec {
    name: "VLP-32C",
    product_id: 0x28,
    lasers: 32,
    elevation_deg: &VLP32C_ELEVATION,
    azimuth_offset_deg: &VLP32C_AZIMUTH,
    vertical_offset_m: &ZERO32,
    distance_resolution_m: 0.004,
    sequences_per_block: 1,
    lasers_per_firing: 2,
    // 16 firings of a pair each 2.304 us and an 18.43 us recharge: 55.296 us.
    firing_interval_us: 2.304,
    sequence_period_us: 55.296,
    timestamp_at_last_firing: false,
};

static HDL32E: ModelSpec = ModelSpec {
    name: "HDL-32E",
    product_id: 0x21,
    lasers: 32,
    elevation_deg: &HDL32E_ELEVATION,
    azimuth_offset_deg: &ZERO32,
    vertical_offset_m: &ZERO32,
    distance_resolution_m: 0.002,
    sequences_per_block: 1,
    lasers_per_firing: 1,
    // 32 firings of 1.152 us and a 9.216 us recharge: 46.08 us.
    firing_interval_us: 1.152,
    sequence_period_us: 46.08,
    timestamp_at_last_firing: true,
};

impl VelodyneModel {
    /// Every supported model.
    pub const ALL: [VelodyneModel; 3] = [VelodyneModel::Vlp16, VelodyneModel::Vlp32c, VelodyneModel::Hdl32e];

    /// The model's geometry and timing.
    pub fn spec(self) -> &'static ModelSpec {
        match self {
            VelodyneModel::Vlp16 => &VLP16,
            VelodyneModel::Vlp32c => &VLP32C,
            VelodyneModel::Hdl32e => &HDL32E,
        }
    }

    /// The model a product id names, if supported (0x24, the Puck Hi-Res, has other angles).
    pub fn from_product_id(id: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.spec().product_id == id)
    }

    /// The message-level model.
    pub fn msg_model(self) -> LidarModel {
        match self {
            VelodyneModel::Vlp16 => LidarModel::Vlp16,
            VelodyneModel::Vlp32c => LidarModel::Vlp32c,
            VelodyneModel::Hdl32e => LidarModel::Hdl32e,
        }
    }
}

impl ModelSpec {
    /// Ring of a laser id: how many lasers point lower (ring 0 is the lowest beam).
    pub fn ring(&self, laser: usize) -> u16 {
        let e = self.elevation_deg[laser];
        self.elevation_deg.iter().filter(|&&o| o < e).count() as u16
    }

    /// Firing time of a laser after the start of its sequence, us: `(laser / lasers_per_firing)
    /// * firing_interval_us`.
    pub fn firing_offset_us(&self, laser: usize) -> f64 {
        (laser / self.lasers_per_firing) as f64 * self.firing_interval_us
    }

    /// Time of a block (single return) or block pair (dual return), us:
    /// `sequences_per_block * sequence_period_us`.
    pub fn block_period_us(&self) -> f64 {
        self.sequences_per_block as f64 * self.sequence_period_us
    }

    /// Firing sequences in one packet: 12 blocks, or 6 block pairs in dual-return mode, times
    /// `sequences_per_block`.
    pub fn sequences_per_packet(&self, dual: bool) -> usize {
        let groups = if dual { 6 } else { 12 };
        groups * self.sequences_per_block
    }

    /// Time one packet covers, us: the sensor sends packets at this period whatever it spins at
    /// (VLP-16 1327.104, VLP-32C 663.552, HDL-32E 552.96 in single-return mode).
    pub fn packet_period_us(&self, dual: bool) -> f64 {
        self.sequences_per_packet(dual) as f64 * self.sequence_period_us
    }

    /// Offset of the packet's first firing from its timestamp, us: 0, or minus the time of the
    /// last firing when the timestamp marks it (HDL-32E: -542.592 us in single-return mode, the
    /// manual's `-542.592 + block * 46.08 + dsr * 1.152`).
    pub fn first_firing_offset_us(&self, dual: bool) -> f64 {
        if self.timestamp_at_last_firing {
            let last_sequence = (self.sequences_per_packet(dual) - 1) as f64 * self.sequence_period_us;
            -(last_sequence + self.firing_offset_us(self.lasers - 1))
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_are_a_permutation_sorted_by_elevation() {
        for m in VelodyneModel::ALL {
            let s = m.spec();
            assert_eq!(s.elevation_deg.len(), s.lasers);
            assert_eq!(s.azimuth_offset_deg.len(), s.lasers);
            assert_eq!(s.vertical_offset_m.len(), s.lasers);
            let mut by_ring = vec![f32::NAN; s.lasers];
            for l in 0..s.lasers {
                let r = s.ring(l) as usize;
                assert!(by_ring[r].is_nan(), "{}: two lasers on ring {r}", s.name);
                by_ring[r] = s.elevation_deg[l];
            }
            assert!(by_ring.windows(2).all(|w| w[0] < w[1]), "{}: {by_ring:?}", s.name);
        }
        assert_eq!(VelodyneModel::Vlp16.spec().ring(0), 0);
        assert_eq!(VelodyneModel::Vlp16.spec().ring(15), 15);
        assert_eq!(VelodyneModel::Vlp16.spec().ring(1), 8);
        assert_eq!(VelodyneModel::Hdl32e.spec().ring(31), 31);
        assert_eq!(VelodyneModel::Vlp32c.spec().ring(29), 31);
    }

    #[test]
    fn timing_matches_the_manuals() {
        let v = VelodyneModel::Vlp16.spec();
        assert!((v.packet_period_us(false) - 1327.104).abs() < 1e-9);
        assert!((v.firing_offset_us(15) - 34.56).abs() < 1e-9);
        let h = VelodyneModel::Hdl32e.spec();
        assert!((h.packet_period_us(false) - 552.96).abs() < 1e-9);
        assert!((h.first_firing_offset_us(false) + 542.592).abs() < 1e-9);
        let c = VelodyneModel::Vlp32c.spec();
        assert!((c.packet_period_us(false) - 663.552).abs() < 1e-9);
        // Pairs: lasers 30 and 31 fire together, the 16th firing.
        assert_eq!(c.firing_offset_us(30), c.firing_offset_us(31));
        assert!((c.firing_offset_us(31) - 15.0 * 2.304).abs() < 1e-9);
        assert_eq!(VelodyneModel::from_product_id(0x28), Some(VelodyneModel::Vlp32c));
        assert_eq!(VelodyneModel::from_product_id(0x24), None);
    }
}

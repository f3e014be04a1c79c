//! The device limits a scene is fitted to: the adapter's own, queried from the device at run
//! time (never assumed), optionally capped by a [`RenderLimits`] value, e.g. to check that an
//! output made for a smaller GPU fits, or to exercise the split path on any adapter.

/// Caps on the device's limits; `None` keeps the device's own value. A cap above the device's
/// value has no effect (the device's is used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RenderLimits {
    /// Largest storage-buffer binding, bytes (`max_storage_buffer_binding_size`).
    pub max_binding_bytes: Option<u64>,
    /// Largest buffer, bytes (`max_buffer_size`).
    pub max_buffer_bytes: Option<u64>,
    /// Largest 2D texture side, pixels (`max_texture_dimension_2d`).
    pub max_texture_side: Option<u32>,
}

/// The limits in force: each the smaller of the device's and the cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceLimits {
    /// Largest storage-buffer binding, bytes.
    pub binding_bytes: u64,
    /// Largest buffer, bytes.
    pub buffer_bytes: u64,
    /// Largest 2D texture side, pixels.
    pub texture_side: u32,
}

impl RenderLimits {
    /// The limits in force on a device with limits `device`.
    pub fn apply(&self, device: &wgpu::Limits) -> DeviceLimits {
        let cap = |d: u64, c: Option<u64>| c.map_or(d, |c| c.min(d));
        DeviceLimits {
            binding_bytes: cap(device.max_storage_buffer_binding_size, self.max_binding_bytes),
            buffer_bytes: cap(device.max_buffer_size, self.max_buffer_bytes),
            texture_side: self
                .max_texture_side
                .map_or(device.max_texture_dimension_2d, |c| c.min(device.max_texture_dimension_2d)),
        }
    }
}

impl DeviceLimits {
    /// Bytes one array bound whole as storage may hold: it must fit one binding and one buffer.
    pub fn array_bytes(&self) -> u64 {
        self.binding_bytes.min(self.buffer_bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_only_lower_the_device_limits() {
        let device = wgpu::Limits::default();
        let none = RenderLimits::default().apply(&device);
        assert_eq!(none.binding_bytes, device.max_storage_buffer_binding_size);
        assert_eq!(none.texture_side, device.max_texture_dimension_2d);
        let capped = RenderLimits {
            max_binding_bytes: Some(1000),
            max_buffer_bytes: Some(u64::MAX),
            max_texture_side: Some(64),
        }
        .apply(&device);
        assert_eq!(
            (capped.binding_bytes, capped.buffer_bytes, capped.texture_side),
            (1000, device.max_buffer_size, 64)
        );
        assert_eq!(capped.array_bytes(), 1000);
    }
}

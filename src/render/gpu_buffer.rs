//! A GPU storage buffer with a CPU copy of what it holds, so only what changed is written.

/// A storage buffer with a CPU copy of what it holds, so only changed elements are written.
pub(crate) struct MirroredBuffer<T> {
    label: &'static str,
    pub(crate) buffer: wgpu::Buffer,
    capacity: usize,
    pub(crate) contents: Vec<T>,
}

impl<T: bytemuck::Pod + PartialEq + Default> MirroredBuffer<T> {
    /// Adds `values` at the end, writing only them unless the buffer must grow (then all is
    /// written to the new one). Returns the bytes written and whether it was reallocated.
    pub(crate) fn append(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, values: &[T]) -> (u64, bool) {
        let start = self.contents.len();
        if start + values.len() <= self.capacity {
            return (self.write(queue, start, values), false);
        }
        self.capacity = (start + values.len()).next_power_of_two();
        self.buffer = Self::allocate(device, self.label, self.capacity);
        self.contents.extend_from_slice(values);
        let bytes: &[u8] = bytemuck::cast_slice(&self.contents);
        queue.write_buffer(&self.buffer, 0, bytes);
        (bytes.len() as u64, true)
    }

    pub(crate) fn new(device: &wgpu::Device, label: &'static str, capacity: usize) -> Self {
        Self { label, buffer: Self::allocate(device, label, capacity), capacity, contents: Vec::new() }
    }

    fn allocate(device: &wgpu::Device, label: &str, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (capacity.max(1) * size_of::<T>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Grows the buffer to hold `len` elements; returns whether it was reallocated (its bind
    /// group must then be rebuilt, and everything is written again).
    pub(crate) fn reserve(&mut self, device: &wgpu::Device, len: usize) -> bool {
        if len <= self.capacity {
            return false;
        }
        self.capacity = len.next_power_of_two();
        self.buffer = Self::allocate(device, self.label, self.capacity);
        self.contents.clear();
        true
    }

    /// Makes the buffer hold `new`, writing only runs of elements that differ. Returns the
    /// bytes written and whether the buffer was reallocated.
    pub(crate) fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, new: &[T]) -> (u64, bool) {
        let reallocated = self.reserve(device, new.len());
        let mut bytes = 0;
        let mut i = 0;
        while i < new.len() {
            if self.contents.get(i) == Some(&new[i]) {
                i += 1;
                continue;
            }
            let start = i;
            while i < new.len() && self.contents.get(i) != Some(&new[i]) {
                i += 1;
            }
            bytes += self.write(queue, start, &new[start..i]);
        }
        self.contents.truncate(new.len());
        (bytes, reallocated)
    }

    /// Sets element `index` (growing the copy as needed) without writing it yet.
    pub(crate) fn set(&mut self, index: usize, value: T) -> bool {
        if self.contents.len() <= index {
            self.contents.resize(index + 1, T::default());
        }
        let changed = self.contents[index] != value;
        self.contents[index] = value;
        changed
    }

    pub(crate) fn write(&mut self, queue: &wgpu::Queue, start: usize, values: &[T]) -> u64 {
        if self.contents.len() < start + values.len() {
            self.contents.resize(start + values.len(), T::default());
        }
        self.contents[start..start + values.len()].copy_from_slice(values);
        let bytes: &[u8] = bytemuck::cast_slice(values);
        queue.write_buffer(&self.buffer, (start * size_of::<T>()) as u64, bytes);
        bytes.len() as u64
    }

    /// Writes the runs of `indices` (sorted) from the CPU copy.
    pub(crate) fn flush(&self, queue: &wgpu::Queue, indices: &[u32]) -> u64 {
        let mut bytes = 0;
        let mut k = 0;
        while k < indices.len() {
            let start = indices[k] as usize;
            let mut end = start + 1;
            while k + 1 < indices.len() && indices[k + 1] as usize == end {
                k += 1;
                end += 1;
            }
            k += 1;
            let run: &[u8] = bytemuck::cast_slice(&self.contents[start..end]);
            queue.write_buffer(&self.buffer, (start * size_of::<T>()) as u64, run);
            bytes += run.len() as u64;
        }
        bytes
    }
}

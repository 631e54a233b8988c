//! A GPU storage buffer with a CPU copy of what it holds, so only what changed is written.

/// A storage buffer with a CPU copy of what it holds, so only changed elements are written.
pub(crate) struct MirroredBuffer<T> {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: usize,
    /// Most elements one binding holds on the device: the buffer grows by powers of two up to
    /// it, never past it unless the contents themselves are longer.
    max_len: usize,
    contents: Vec<T>,
}

impl<T: bytemuck::Pod + PartialEq + Default> MirroredBuffer<T> {
    /// Adds `values` at the end, writing only them unless the buffer must grow (then all is
    /// written to the new one). Returns the bytes written and whether it was reallocated.
    pub(crate) fn append(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, values: &[T]) -> (u64, bool) {
        let start = self.contents.len();
        if start + values.len() <= self.capacity {
            return (self.write(queue, start, values), false);
        }
        self.capacity = self.grown_capacity(start + values.len());
        self.buffer = Self::allocate(device, self.label, self.capacity);
        self.contents.extend_from_slice(values);
        let bytes: &[u8] = bytemuck::cast_slice(&self.contents);
        queue.write_buffer(&self.buffer, 0, bytes);
        (bytes.len() as u64, true)
    }

    /// The GPU buffer (made again when it grows: bind groups on it must be made again).
    pub(crate) fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// What the buffer holds.
    pub(crate) fn contents(&self) -> &[T] {
        &self.contents
    }

    pub(crate) fn new(device: &wgpu::Device, label: &'static str, capacity: usize) -> Self {
        let limits = device.limits();
        let max_bytes = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let max_len = (max_bytes / size_of::<T>() as u64).max(1) as usize;
        Self { label, buffer: Self::allocate(device, label, capacity), capacity, max_len, contents: Vec::new() }
    }

    /// The capacity to grow to for `len` elements: the next power of two, but no more than one
    /// binding holds (a list of 300,000 objects must not ask for a 524,288-object binding).
    fn grown_capacity(&self, len: usize) -> usize {
        if len <= self.max_len { len.next_power_of_two().min(self.max_len) } else { len }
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
        self.capacity = self.grown_capacity(len);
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

/// Elements spread over storage buffers ("pages") of at most `per_page` elements each, so a list
/// longer than one binding may hold (128 MiB on lavapipe: 262,144 objects) is still drawn: each
/// draw binds the one page its elements are in. `per_page` is a power of two, so a page's
/// buffer, which grows by powers of two, never outgrows the binding.
pub(crate) struct PagedBuffer<T> {
    label: &'static str,
    per_page: usize,
    pages: Vec<MirroredBuffer<T>>,
}

impl<T: bytemuck::Pod + PartialEq + Default> PagedBuffer<T> {
    /// A buffer with one small page; `max_bytes` is what one binding may hold on the device.
    pub(crate) fn new(device: &wgpu::Device, label: &'static str, max_bytes: u64) -> Self {
        let per_page = elements_per_binding::<T>(max_bytes);
        Self { label, per_page, pages: vec![MirroredBuffer::new(device, label, 64.min(per_page))] }
    }

    /// The pages, in order.
    pub(crate) fn pages(&self) -> &[MirroredBuffer<T>] {
        &self.pages
    }

    /// Elements one page holds.
    pub(crate) fn per_page(&self) -> usize {
        self.per_page
    }

    /// Makes pages hold at most `per_page` elements from now on (a power of two: see
    /// [`elements_per_binding`]; tests page small scenes as a device's limit pages big ones).
    /// Every page is made again.
    pub(crate) fn set_per_page(&mut self, device: &wgpu::Device, per_page: usize) {
        self.per_page = prev_power_of_two(per_page.max(1));
        self.pages = vec![MirroredBuffer::new(device, self.label, 64.min(self.per_page))];
    }

    /// The page of element `index` and its index in that page.
    pub(crate) fn locate(&self, index: usize) -> (usize, usize) {
        (index / self.per_page, index % self.per_page)
    }

    /// Grows the pages to hold `len` elements; returns whether a page was made or reallocated
    /// (bind groups must then be rebuilt, and everything written again). Pages past what `len`
    /// needs are kept, as one buffer keeps its size when the list shrinks.
    pub(crate) fn reserve(&mut self, device: &wgpu::Device, len: usize) -> bool {
        let mut moved = false;
        while self.pages.len() < len.div_ceil(self.per_page) {
            self.pages.push(MirroredBuffer::new(device, self.label, 64.min(self.per_page)));
            moved = true;
        }
        for (i, page) in self.pages.iter_mut().enumerate() {
            let wanted = len.saturating_sub(i * self.per_page).min(self.per_page);
            moved |= page.reserve(device, wanted);
        }
        moved
    }

    /// Sets element `index` without writing it yet; returns whether it changed.
    pub(crate) fn set(&mut self, index: usize, value: T) -> bool {
        let (page, at) = self.locate(index);
        self.pages[page].set(at, value)
    }

    /// Writes element `index` now; returns the bytes written.
    pub(crate) fn write(&mut self, queue: &wgpu::Queue, index: usize, value: T) -> u64 {
        let (page, at) = self.locate(index);
        self.pages[page].write(queue, at, &[value])
    }

    /// Writes the elements at `indices` (sorted) from the CPU copies; returns the bytes written.
    pub(crate) fn flush(&self, queue: &wgpu::Queue, indices: &[u32]) -> u64 {
        let mut bytes = 0;
        let mut rest = indices;
        while let Some(&first) = rest.first() {
            let page = first as usize / self.per_page;
            let end = rest.partition_point(|&i| (i as usize) / self.per_page == page);
            let local: Vec<u32> = rest[..end].iter().map(|&i| (i as usize % self.per_page) as u32).collect();
            bytes += self.pages[page].flush(queue, &local);
            rest = &rest[end..];
        }
        bytes
    }

    /// Makes the pages hold `new`, writing only runs that differ. Returns the bytes written and
    /// whether a page was made or reallocated.
    pub(crate) fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, new: &[T]) -> (u64, bool) {
        let mut moved = false;
        while self.pages.len() < new.len().div_ceil(self.per_page) {
            self.pages.push(MirroredBuffer::new(device, self.label, 64.min(self.per_page)));
            moved = true;
        }
        let mut bytes = 0;
        for (i, page) in self.pages.iter_mut().enumerate() {
            let start = (i * self.per_page).min(new.len());
            let end = (start + self.per_page).min(new.len());
            let (written, reallocated) = page.update(device, queue, &new[start..end]);
            bytes += written;
            moved |= reallocated;
        }
        (bytes, moved)
    }
}

/// Elements of `T` one binding of `max_bytes` holds, rounded down to a power of two.
pub(crate) fn elements_per_binding<T>(max_bytes: u64) -> usize {
    prev_power_of_two((max_bytes / size_of::<T>() as u64).max(1) as usize)
}

fn prev_power_of_two(n: usize) -> usize {
    if n.is_power_of_two() { n } else { n.next_power_of_two() / 2 }
}

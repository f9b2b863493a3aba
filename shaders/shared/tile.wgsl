// Which pixel and sample a tile's path slot renders, and which film pixel a contribution
// lands in.
//
// Paired tiles (params.adaptive.z = 1, Plan::paired) are (pixel, sample) pairs that the host
// writes to pixel_list before each batch (light tracing: light path indices for pixels): a tile
// is the pairs push.first_pixel .. + push.count, so a tile of few pixels holds several of their
// samples and fills the wavefront. An adaptive render (film::adaptive) lists only the pixels
// that go on, and its film holds the even samples, the odd ones, and bdpt's t = 1 splats of
// each, as films of the image one after another (film::adaptive::regions: strides
// params.adaptive.x and .y); an image smaller than the wavefront lists every pixel, into one
// film. Otherwise a tile is the pixels first_pixel .. + count, all at sample push.a.

// The pixel of path slot `slot` of the tile.
fn tile_pixel(slot: u32) -> u32 {
    if params.adaptive.z != 0u {
        return pixel_list[2u * (push.first_pixel + slot)];
    }
    return push.first_pixel + slot;
}

// The sample of path slot `slot` of the tile.
fn tile_sample(slot: u32) -> u32 {
    if params.adaptive.z != 0u {
        return pixel_list[2u * (push.first_pixel + slot) + 1u];
    }
    return push.a;
}

// The film pixel of a contribution of sample `sample` to image pixel `pixel` (`light`: a bdpt
// t = 1 splat): the pixel itself unless the render is adaptive.
fn film_pixel(pixel: u32, sample: u32, light: bool) -> u32 {
    return pixel + (sample & 1u) * params.adaptive.x + select(0u, params.adaptive.y, light);
}

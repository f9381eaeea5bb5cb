//! A small PNG writer for the camera's frames (8-bit RGB), so dumping frames needs no image
//! library: each row gets the PNG filter of least absolute residual (the usual heuristic), and
//! the filtered bytes are deflated with run matches at distances 1 and 3 (a byte or a pixel
//! repeated: flat sky, filtered gradients) and a dynamic Huffman code per block of 32k tokens,
//! like zlib's `Z_RLE` strategy. A noisy 1280x720 frame packs to about half its raw size.

use super::CameraError;
use std::path::Path;

/// Writes `rgb` (`width * height * 3` bytes, row-major) as a PNG file.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), CameraError> {
    let bytes = encode_png(width, height, rgb)?;
    std::fs::write(path, bytes).map_err(|source| CameraError::Io { path: path.display().to_string(), source })
}

/// Encodes `rgb` (`width * height * 3` bytes, row-major) as a PNG.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, CameraError> {
    let (w, h) = (width as usize, height as usize);
    if w == 0 || h == 0 || w.checked_mul(h).and_then(|n| n.checked_mul(3)) != Some(rgb.len()) {
        return Err(CameraError::Size { width, height, len: rgb.len() });
    }
    let filtered = filter_rows(w, h, rgb);
    let mut z = vec![0x78, 0x01];
    deflate(&filtered, &mut z);
    z.extend_from_slice(&adler32(&filtered).to_be_bytes());
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8 bits, RGB, deflate, adaptive filters, no interlace
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    Ok(out)
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// CRC-32 (ISO 3309, PNG's), bitwise table built on the fly.
pub(crate) fn crc32(data: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (n, t) in table.iter_mut().enumerate() {
        let mut c = n as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
        *t = c;
    }
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = table[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

/// Adler-32 (zlib's checksum).
pub(crate) fn adler32(data: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for block in data.chunks(5552) {
        for &x in block {
            a += x as u32;
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

/// Each row prefixed by its filter type, filtered (PNG filters 0-4, 3 bytes per pixel).
fn filter_rows(w: usize, h: usize, rgb: &[u8]) -> Vec<u8> {
    let stride = 3 * w;
    let mut out = Vec::with_capacity(h * (stride + 1));
    let zero = vec![0u8; stride];
    let mut cand = vec![vec![0u8; stride]; 5];
    for y in 0..h {
        let row = &rgb[y * stride..(y + 1) * stride];
        let up = if y > 0 { &rgb[(y - 1) * stride..y * stride] } else { &zero[..] };
        for i in 0..stride {
            let a = if i >= 3 { row[i - 3] } else { 0 };
            let b = up[i];
            let c = if i >= 3 { up[i - 3] } else { 0 };
            let x = row[i];
            cand[0][i] = x;
            cand[1][i] = x.wrapping_sub(a);
            cand[2][i] = x.wrapping_sub(b);
            cand[3][i] = x.wrapping_sub(((a as u16 + b as u16) / 2) as u8);
            cand[4][i] = x.wrapping_sub(paeth(a, b, c));
        }
        let cost = |v: &[u8]| v.iter().map(|&b| (b as i8).unsigned_abs() as u32).sum::<u32>();
        let best = (0..5).min_by_key(|&k| cost(&cand[k])).unwrap_or(0);
        out.push(best as u8);
        out.extend_from_slice(&cand[best]);
    }
    out
}

fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let p = a as i16 + b as i16 - c as i16;
    let (pa, pb, pc) = ((p - a as i16).abs(), (p - b as i16).abs(), (p - c as i16).abs());
    if pa <= pb && pa <= pc {
        a
    } else if pb <= pc {
        b
    } else {
        c
    }
}

/// Base lengths of the length codes 257..=285, and their extra bits.
const LEN_BASE: [u16; 29] =
    [3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258];
const LEN_EXTRA: [u8; 29] = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];
/// Order in which the code-length code's lengths are sent.
const CL_ORDER: [usize; 19] = [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];

/// A literal byte, or a match of `len` bytes at distance `dist` (1 or 3).
#[derive(Clone, Copy)]
enum Token {
    Lit(u8),
    Match { len: u16, dist: u8 },
}

/// LSB-first bit writer.
struct Bits<'a> {
    out: &'a mut Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits<'_> {
    #[inline]
    fn put(&mut self, value: u32, bits: u32) {
        self.acc |= (value as u64) << self.n;
        self.n += bits;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    fn flush(&mut self) {
        if self.n > 0 {
            self.out.push(self.acc as u8);
        }
        self.acc = 0;
        self.n = 0;
    }
}

/// Deflates `data` (RFC 1951) onto `out`.
fn deflate(data: &[u8], out: &mut Vec<u8>) {
    let mut len_code = [0u8; 259];
    for (len, code) in len_code.iter_mut().enumerate().skip(3) {
        *code = (LEN_BASE.iter().rposition(|&b| b as usize <= len).unwrap_or(0)) as u8;
    }
    let mut tokens: Vec<Token> = Vec::with_capacity(1 << 15);
    let mut bits = Bits { out, acc: 0, n: 0 };
    let mut i = 0;
    while i < data.len() {
        let run = |dist: usize| {
            if i < dist {
                return 0;
            }
            let max = (data.len() - i).min(258);
            (0..max).take_while(|&k| data[i + k] == data[i + k - dist]).count()
        };
        let (r1, r3) = (run(1), run(3));
        let (len, dist) = if r1 >= r3 { (r1, 1) } else { (r3, 3) };
        if len >= 3 {
            tokens.push(Token::Match { len: len as u16, dist });
            i += len;
        } else {
            tokens.push(Token::Lit(data[i]));
            i += 1;
        }
        if tokens.len() == 1 << 15 {
            block(&tokens, false, &len_code, &mut bits);
            tokens.clear();
        }
    }
    block(&tokens, true, &len_code, &mut bits);
    bits.flush();
}

/// One dynamic-Huffman block of `tokens`.
fn block(tokens: &[Token], last: bool, len_code: &[u8; 259], bits: &mut Bits) {
    let mut lit_f = [0u32; 286];
    let mut dist_f = [0u32; 30];
    for t in tokens {
        match *t {
            Token::Lit(b) => lit_f[b as usize] += 1,
            Token::Match { len, dist } => {
                lit_f[257 + len_code[len as usize] as usize] += 1;
                dist_f[dist as usize - 1] += 1;
            }
        }
    }
    lit_f[256] = 1;
    let lit_len = code_lengths(&lit_f, 15);
    let dist_len = code_lengths(&dist_f, 15);
    let hlit = (257..=286).rev().find(|&n| lit_len[n - 1] != 0).unwrap_or(257).max(257);
    let hdist = (1..=30).rev().find(|&n| dist_len[n - 1] != 0).unwrap_or(1);
    // The code lengths, run-length coded with 16 (repeat 3-6), 17 (3-10 zeros), 18 (11-138).
    let seq: Vec<u8> = lit_len[..hlit].iter().chain(&dist_len[..hdist]).copied().collect();
    let mut cl: Vec<(u8, u8, u8)> = Vec::new(); // (symbol, extra value, extra bits)
    let mut k = 0;
    while k < seq.len() {
        let v = seq[k];
        let mut r = seq[k..].iter().take_while(|&&x| x == v).count();
        k += r;
        if v == 0 {
            while r >= 11 {
                let n = r.min(138);
                cl.push((18, (n - 11) as u8, 7));
                r -= n;
            }
            if r >= 3 {
                cl.push((17, (r - 3) as u8, 3));
                r = 0;
            }
        } else {
            cl.push((v, 0, 0));
            r -= 1;
            while r >= 3 {
                let n = r.min(6);
                cl.push((16, (n - 3) as u8, 2));
                r -= n;
            }
        }
        for _ in 0..r {
            cl.push((v, 0, 0));
        }
    }
    let mut cl_f = [0u32; 19];
    for &(s, _, _) in &cl {
        cl_f[s as usize] += 1;
    }
    let cl_len = code_lengths(&cl_f, 7);
    let hclen = (4..=19).rev().find(|&n| cl_len[CL_ORDER[n - 1]] != 0).unwrap_or(4);
    let lit_code = canonical(&lit_len);
    let dist_code = canonical(&dist_len);
    let cl_code = canonical(&cl_len);

    bits.put(last as u32, 1);
    bits.put(2, 2);
    bits.put((hlit - 257) as u32, 5);
    bits.put((hdist - 1) as u32, 5);
    bits.put((hclen - 4) as u32, 4);
    for &s in &CL_ORDER[..hclen] {
        bits.put(cl_len[s] as u32, 3);
    }
    for &(s, extra, n) in &cl {
        bits.put(cl_code[s as usize], cl_len[s as usize] as u32);
        if n > 0 {
            bits.put(extra as u32, n as u32);
        }
    }
    for t in tokens {
        match *t {
            Token::Lit(b) => bits.put(lit_code[b as usize], lit_len[b as usize] as u32),
            Token::Match { len, dist } => {
                let c = len_code[len as usize] as usize;
                bits.put(lit_code[257 + c], lit_len[257 + c] as u32);
                if LEN_EXTRA[c] > 0 {
                    bits.put((len - LEN_BASE[c]) as u32, LEN_EXTRA[c] as u32);
                }
                let d = dist as usize - 1; // codes 0..=3 are distances 1..=4, no extra bits
                bits.put(dist_code[d], dist_len[d] as u32);
            }
        }
    }
    bits.put(lit_code[256], lit_len[256] as u32);
}

/// Huffman code lengths for `freq`, at most `limit` bits (frequencies are halved until the tree
/// fits). A lone symbol gets a partner so the code is complete.
fn code_lengths(freq: &[u32], limit: u8) -> Vec<u8> {
    let mut f: Vec<u32> = freq.to_vec();
    let used: Vec<usize> = (0..f.len()).filter(|&i| f[i] > 0).collect();
    let mut len = vec![0u8; f.len()];
    match used.len() {
        0 => {
            len[0] = 1;
            len[1] = 1;
            return len;
        }
        1 => {
            len[used[0]] = 1;
            len[if used[0] == 0 { 1 } else { 0 }] = 1;
            return len;
        }
        _ => {}
    }
    loop {
        // Two-queue Huffman over the sorted leaves; `parent` links nodes to their parent.
        let mut leaves: Vec<(u32, usize)> = used.iter().map(|&i| (f[i], i)).collect();
        leaves.sort_unstable();
        let n = leaves.len();
        let mut weight: Vec<u64> = leaves.iter().map(|l| l.0 as u64).collect();
        let mut parent = vec![usize::MAX; 2 * n - 1];
        let (mut qa, mut qb) = (0usize, n); // next leaf, next internal node
        for node in n..2 * n - 1 {
            let mut pick = || {
                let take_leaf = qa < n && (qb >= node || weight[qa] <= weight[qb]);
                if take_leaf {
                    qa += 1;
                    qa - 1
                } else {
                    qb += 1;
                    qb - 1
                }
            };
            let (a, b) = (pick(), pick());
            weight.push(weight[a] + weight[b]);
            parent[a] = node;
            parent[b] = node;
        }
        let mut depth = vec![0u8; 2 * n - 1];
        for node in (0..2 * n - 2).rev() {
            depth[node] = depth[parent[node]] + 1;
        }
        if depth[..n].iter().all(|&d| d <= limit) {
            for (k, &(_, sym)) in leaves.iter().enumerate() {
                len[sym] = depth[k];
            }
            return len;
        }
        for &i in &used {
            f[i] = (f[i] / 2).max(1);
        }
    }
}

/// Canonical codes of `len`, bit-reversed for the LSB-first writer.
fn canonical(len: &[u8]) -> Vec<u32> {
    let mut count = [0u32; 16];
    for &l in len {
        count[l as usize] += 1;
    }
    count[0] = 0;
    let mut next = [0u32; 16];
    let mut code = 0;
    for bits in 1..16 {
        code = (code + count[bits - 1]) << 1;
        next[bits] = code;
    }
    len.iter()
        .map(|&l| {
            if l == 0 {
                return 0;
            }
            let c = next[l as usize];
            next[l as usize] += 1;
            c.reverse_bits() >> (32 - l as u32)
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A minimal inflate (stored, fixed and dynamic blocks) to check the writer against.
    pub(crate) fn inflate(z: &[u8]) -> Vec<u8> {
        struct In<'a> {
            d: &'a [u8],
            pos: usize,
        }
        impl In<'_> {
            fn bit(&mut self) -> u32 {
                let b = (self.d[self.pos / 8] >> (self.pos % 8)) & 1;
                self.pos += 1;
                b as u32
            }
            fn bits(&mut self, n: u32) -> u32 {
                (0..n).fold(0, |v, k| v | (self.bit() << k))
            }
        }
        fn decoder(len: &[u8]) -> Vec<(u32, u8, usize)> {
            let codes = canonical(len);
            (0..len.len())
                .filter(|&s| len[s] > 0)
                .map(|s| (codes[s].reverse_bits() >> (32 - len[s] as u32), len[s], s))
                .collect()
        }
        fn sym(inp: &mut In, dec: &[(u32, u8, usize)]) -> usize {
            let (mut code, mut n) = (0u32, 0u8);
            loop {
                code = (code << 1) | inp.bit();
                n += 1;
                if let Some(&(_, _, s)) = dec.iter().find(|&&(c, l, _)| l == n && c == code) {
                    return s;
                }
                assert!(n <= 15, "bad code");
            }
        }
        const DIST_BASE: [u32; 30] = [
            1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073,
            4097, 6145, 8193, 12289, 16385, 24577,
        ];
        let mut inp = In { d: &z[2..], pos: 0 };
        let mut out = Vec::new();
        loop {
            let last = inp.bit();
            let kind = inp.bits(2);
            let (lit, dist) = match kind {
                0 => {
                    inp.pos = inp.pos.div_ceil(8) * 8;
                    let n = inp.bits(16) as usize;
                    inp.bits(16);
                    for _ in 0..n {
                        out.push(inp.bits(8) as u8);
                    }
                    if last == 1 {
                        break;
                    }
                    continue;
                }
                1 => {
                    let mut l = vec![8u8; 288];
                    l[144..256].iter_mut().for_each(|x| *x = 9);
                    l[256..280].iter_mut().for_each(|x| *x = 7);
                    (decoder(&l), decoder(&[5u8; 30]))
                }
                2 => {
                    let hlit = inp.bits(5) as usize + 257;
                    let hdist = inp.bits(5) as usize + 1;
                    let hclen = inp.bits(4) as usize + 4;
                    let mut cl = [0u8; 19];
                    for &s in &CL_ORDER[..hclen] {
                        cl[s] = inp.bits(3) as u8;
                    }
                    let cld = decoder(&cl);
                    let mut lens = Vec::new();
                    while lens.len() < hlit + hdist {
                        match sym(&mut inp, &cld) {
                            s @ 0..=15 => lens.push(s as u8),
                            16 => {
                                let p = *lens.last().expect("repeat with nothing before");
                                let n = 3 + inp.bits(2);
                                lens.extend((0..n).map(|_| p));
                            }
                            17 => lens.extend((0..3 + inp.bits(3)).map(|_| 0)),
                            _ => lens.extend((0..11 + inp.bits(7)).map(|_| 0)),
                        }
                    }
                    (decoder(&lens[..hlit]), decoder(&lens[hlit..]))
                }
                _ => panic!("reserved block type"),
            };
            loop {
                let s = sym(&mut inp, &lit);
                match s {
                    0..=255 => out.push(s as u8),
                    256 => break,
                    _ => {
                        let c = s - 257;
                        let len = LEN_BASE[c] as usize + inp.bits(LEN_EXTRA[c] as u32) as usize;
                        let dc = sym(&mut inp, &dist);
                        let extra = if dc < 4 { 0 } else { (dc as u32 - 2) / 2 };
                        let d = (DIST_BASE[dc] + inp.bits(extra)) as usize;
                        for _ in 0..len {
                            out.push(out[out.len() - d]);
                        }
                    }
                }
            }
            if last == 1 {
                break;
            }
        }
        out
    }

    /// The pixels of a PNG this module wrote (undoing the filters).
    pub(crate) fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
        assert_eq!(&png[..8], &[0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A]);
        let (mut pos, mut w, mut h, mut idat) = (8, 0, 0, Vec::new());
        while pos < png.len() {
            let n = u32::from_be_bytes(png[pos..pos + 4].try_into().unwrap()) as usize;
            let kind = &png[pos + 4..pos + 8];
            let data = &png[pos + 8..pos + 8 + n];
            let crc = u32::from_be_bytes(png[pos + 8 + n..pos + 12 + n].try_into().unwrap());
            assert_eq!(crc, crc32(&png[pos + 4..pos + 8 + n]), "chunk CRC");
            match kind {
                b"IHDR" => {
                    w = u32::from_be_bytes(data[0..4].try_into().unwrap());
                    h = u32::from_be_bytes(data[4..8].try_into().unwrap());
                    assert_eq!(&data[8..], &[8, 2, 0, 0, 0]);
                }
                b"IDAT" => idat.extend_from_slice(data),
                _ => {}
            }
            pos += 12 + n;
        }
        let raw = inflate(&idat);
        let n = raw.len();
        assert_eq!(u32::from_be_bytes(idat[idat.len() - 4..].try_into().unwrap()), adler32(&raw));
        let stride = 3 * w as usize;
        assert_eq!(n, h as usize * (stride + 1));
        let mut px = vec![0u8; h as usize * stride];
        for y in 0..h as usize {
            let f = raw[y * (stride + 1)];
            for i in 0..stride {
                let x = raw[y * (stride + 1) + 1 + i];
                let a = if i >= 3 { px[y * stride + i - 3] } else { 0 };
                let b = if y > 0 { px[(y - 1) * stride + i] } else { 0 };
                let c = if i >= 3 && y > 0 { px[(y - 1) * stride + i - 3] } else { 0 };
                px[y * stride + i] = match f {
                    0 => x,
                    1 => x.wrapping_add(a),
                    2 => x.wrapping_add(b),
                    3 => x.wrapping_add(((a as u16 + b as u16) / 2) as u8),
                    _ => x.wrapping_add(paeth(a, b, c)),
                };
            }
        }
        (w, h, px)
    }

    #[test]
    fn png_round_trips_flat_noisy_and_gradient_images() {
        let (w, h) = (97u32, 61u32);
        let mut rng = crate::sensors::noise::FastRng::new(3);
        let mut img = vec![0u8; (w * h * 3) as usize];
        for (i, p) in img.iter_mut().enumerate() {
            let (x, y) = ((i / 3) % w as usize, (i / 3) / w as usize);
            *p = match y / 20 {
                0 => 200,                                 // flat: long runs
                1 => (x * 2 + i % 3 * 40) as u8,          // gradient: pixel repeats after Sub
                _ => (rng.next_u64() >> 56) as u8 | 0x10, // noise: literals
            };
        }
        let png = encode_png(w, h, &img).unwrap();
        let (dw, dh, px) = decode(&png);
        assert_eq!((dw, dh), (w, h));
        assert!(px == img, "pixels differ after a round trip");
        assert!(matches!(encode_png(w, h, &img[1..]), Err(CameraError::Size { .. })));
        // Known checksums.
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }

    #[test]
    fn huffman_lengths_respect_the_limit_and_are_complete() {
        // Fibonacci frequencies make the deepest possible tree.
        let mut f = vec![0u32; 30];
        let (mut a, mut b) = (1u32, 1u32);
        for x in f.iter_mut() {
            *x = a;
            (a, b) = (b, a.saturating_add(b));
        }
        let l = code_lengths(&f, 7);
        assert!(l.iter().all(|&x| (1..=7).contains(&x)));
        let kraft: f64 = l.iter().map(|&x| 0.5f64.powi(x as i32)).sum();
        assert!((kraft - 1.0).abs() < 1e-12, "kraft {kraft}");
    }
}

// A minimal LZ4 frame decoder for the conformance test, written from the format descriptions
// (lz4 repository: doc/lz4_Frame_format.md, doc/lz4_Block_format.md), so that @mcap/core, which
// has no decompressor built in, reads topspin's lz4 chunks. Checksums are skipped (the MCAP
// chunk CRC, which @mcap/core checks, covers the content); dictionaries are not supported.
function u32(b, at) {
  return (b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (b[at + 3] << 24)) >>> 0;
}

function decodeBlock(src, p, end, out, o) {
  while (p < end) {
    const token = src[p++];
    let literals = token >> 4;
    if (literals === 15) {
      let b;
      do {
        b = src[p++];
        literals += b;
      } while (b === 255);
    }
    out.set(src.subarray(p, p + literals), o);
    o += literals;
    p += literals;
    if (p >= end) break;  // the last sequence has literals only
    const offset = src[p] | (src[p + 1] << 8);
    p += 2;
    let length = token & 15;
    if (length === 15) {
      let b;
      do {
        b = src[p++];
        length += b;
      } while (b === 255);
    }
    length += 4;
    if (offset === 0 || offset > o) throw new Error(`lz4: match offset ${offset} at output ${o}`);
    for (let i = 0; i < length; ++i, ++o) out[o] = out[o - offset];  // matches may overlap
  }
  return o;
}

// @mcap/core DecompressHandlers signature: (buffer, decompressedSize: bigint) => Uint8Array.
export function lz4FrameDecompress(src, size) {
  const out = new Uint8Array(Number(size));
  let p = 0;
  let o = 0;
  while (p < src.length) {
    const magic = u32(src, p);
    if ((magic & 0xfffffff0) === 0x184d2a50) {  // skippable frame
      p += 8 + u32(src, p + 4);
      continue;
    }
    if (magic !== 0x184d2204) throw new Error(`lz4: no frame magic at ${p}`);
    const flg = src[p + 4];
    p += 6;  // magic, FLG, BD
    if (flg >> 6 !== 1) throw new Error("lz4: unknown frame version");
    if (flg & 1) throw new Error("lz4: dictionaries are not supported");
    const blockChecksum = (flg >> 4) & 1;
    if ((flg >> 3) & 1) p += 8;  // content size
    p += 1;  // header checksum
    for (;;) {
      const word = u32(src, p);
      p += 4;
      if (word === 0) break;  // end mark
      const n = word & 0x7fffffff;
      if (word & 0x80000000) {
        out.set(src.subarray(p, p + n), o);  // stored uncompressed
        o += n;
      } else {
        o = decodeBlock(src, p, p + n, out, o);
      }
      p += n + (blockChecksum ? 4 : 0);
    }
    if ((flg >> 2) & 1) p += 4;  // content checksum
  }
  if (o !== out.length) throw new Error(`lz4: decoded ${o} bytes, the chunk declares ${out.length}`);
  return out;
}

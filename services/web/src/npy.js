// Reads a joints .npy file (T x 22 x 3, float32 or float64, C order) as a Motion message; a
// features file (T x 263) is only recognised ({features: true}).

export function parseNpy(buffer, name) {
  const bytes = new Uint8Array(buffer);
  const magic = [0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59];
  if (bytes.length < 10 || magic.some((b, i) => bytes[i] !== b)) throw new Error(`${name}: not a .npy file (no \\x93NUMPY magic)`);
  const major = bytes[6];
  if (major < 1 || major > 3) throw new Error(`${name}: .npy format version ${major} is not one of 1, 2, 3`);
  const start = major >= 2 ? 12 : 10;
  if (bytes.length < start) throw new Error(`${name}: the file ends inside its header`);
  const view = new DataView(buffer);
  const headerLen = major >= 2 ? view.getUint32(8, true) : view.getUint16(8, true);
  if (start + headerLen > bytes.length) throw new Error(`${name}: the header runs past the end of the file`);
  const header = new TextDecoder('latin1').decode(bytes.subarray(start, start + headerLen));
  const descr = /'descr':\s*'([^']+)'/.exec(header);
  const order = /'fortran_order':\s*(True|False)/.exec(header);
  const shape = /'shape':\s*\(([^)]*)\)/.exec(header);
  if (!descr || !order || !shape) throw new Error(`${name}: cannot read the header ${header.trim()}`);
  if (order[1] === 'True') throw new Error(`${name}: Fortran order is not supported; save it in C order`);
  const dims = shape[1].split(',').map((s) => s.trim()).filter((s) => s).map(Number);
  // HumanML3D features: the server reads them (/api/import), the page does not.
  if (dims.length === 2 && dims[1] === 263) return { features: true };
  if (dims.length !== 3 || dims[1] !== 22 || dims[2] !== 3) throw new Error(`${name}: shape (${dims.join(', ')}), expected (frames, 22, 3) joint positions`);
  if (!Number.isInteger(dims[0]) || dims[0] < 2) throw new Error(`${name}: ${dims[0]} frames; a motion needs at least 2`);
  const count = dims[0] * 66;
  const offset = start + headerLen;
  const width = descr[1] === '<f8' ? 8 : 4;
  if (bytes.length < offset + count * width) throw new Error(`${name}: ${bytes.length - offset} bytes of data, the shape needs ${count * width}`);
  let values;
  if (descr[1] === '<f4') values = new Float32Array(buffer.slice(offset, offset + count * 4));
  else if (descr[1] === '<f8') values = Float32Array.from(new Float64Array(buffer.slice(offset, offset + count * 8)));
  else throw new Error(`${name}: dtype ${descr[1]}, expected little-endian float32 (<f4) or float64 (<f8)`);
  if (values.length !== count) throw new Error(`${name}: ${values.length} values, the shape needs ${count}`);
  if (!values.every(Number.isFinite)) throw new Error(`${name}: holds NaN or infinite positions`);
  return { frames: dims[0], joints: 22, fps: 20, positions: Array.from(values) };
}

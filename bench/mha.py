"""MetaImage (.mha, uncompressed, one file) float32 volumes and stacks, read and written with
numpy: the format fvr reads and writes through ITK and the peer reads without ITK."""
import numpy as np

_TYPES = {"MET_FLOAT": "<f4", "MET_DOUBLE": "<f8", "MET_SHORT": "<i2", "MET_USHORT": "<u2",
          "MET_UCHAR": "u1", "MET_CHAR": "i1", "MET_INT": "<i4", "MET_UINT": "<u4"}


def read_header(path):
    """The header's fields as strings, and the byte offset of the voxels."""
    fields = {}
    with open(path, "rb") as f:
        while True:
            line = f.readline()
            if not line:
                raise ValueError(f"{path}: no ElementDataFile line")
            key, _, value = line.decode("ascii").partition("=")
            fields[key.strip()] = value.strip()
            if key.strip() == "ElementDataFile":
                return fields, f.tell()


def read(path):
    """(array indexed [z, y, x] as float32, spacing (x, y, z), origin (x, y, z))."""
    h, offset = read_header(path)
    if h.get("CompressedData", "False") == "True":
        raise ValueError(f"{path}: compressed MetaImage is not supported here")
    if h["ElementDataFile"] != "LOCAL":
        raise ValueError(f"{path}: detached data file not supported here")
    if h.get("BinaryDataByteOrderMSB", "False") == "True":
        raise ValueError(f"{path}: big-endian data not supported here")
    if int(h.get("ElementNumberOfChannels", "1")) != 1:
        raise ValueError(f"{path}: not a scalar image")
    size = [int(v) for v in h["DimSize"].split()]
    if len(size) != 3:
        raise ValueError(f"{path}: not 3-D")
    spacing = [float(v) for v in h.get("ElementSpacing", "1 1 1").split()]
    origin = [float(v) for v in h.get("Offset", h.get("Origin", "0 0 0")).split()]
    matrix = [float(v) for v in h.get("TransformMatrix", "1 0 0 0 1 0 0 0 1").split()]
    if not np.allclose(matrix, [1, 0, 0, 0, 1, 0, 0, 0, 1]):
        raise ValueError(f"{path}: direction other than the identity")
    data = np.fromfile(path, dtype=_TYPES[h["ElementType"]], offset=offset,
                       count=size[0] * size[1] * size[2])
    return data.reshape(size[2], size[1], size[0]).astype(np.float32), spacing, origin


def write(path, array, spacing=(1, 1, 1), origin=(0, 0, 0)):
    """Writes a [z, y, x] array as float32 MetaImage."""
    a = np.ascontiguousarray(array, dtype="<f4")
    nz, ny, nx = a.shape
    header = ("ObjectType = Image\nNDims = 3\nBinaryData = True\n"
              "BinaryDataByteOrderMSB = False\nCompressedData = False\n"
              "TransformMatrix = 1 0 0 0 1 0 0 0 1\n"
              f"Offset = {' '.join(repr(float(v)) for v in origin)}\n"
              "CenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\n"
              f"ElementSpacing = {' '.join(repr(float(v)) for v in spacing)}\n"
              f"DimSize = {nx} {ny} {nz}\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(a.tobytes())

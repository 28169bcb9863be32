"""A glTF material's textures as dermis maps, in the colour spaces the glTF spec gives them: the base
colour (sRGB, times baseColorFactor), the normal map and the occlusion (its red channel), linear."""

from __future__ import annotations

import io

import numpy as np

from ..errors import DermisError
from .gltf_data import GltfFile
from .maps import MapImage

# glTF texture slot -> (dermis map kind, colour space, channel: None for all)
SLOTS = (("baseColorTexture", "color", "srgb", None), ("normalTexture", "normal", "linear", None),
         ("occlusionTexture", "ao", "linear", 0))
NOT_READ = {"metallicRoughnessTexture": "dermis' specular comes from its own oiliness map",
            "emissiveTexture": "skin does not glow"}


def _image_index(gltf: GltfFile, texture_index, where: str) -> int:
    texture = gltf.item("textures", texture_index, where)
    extensions = texture.get("extensions") if isinstance(texture.get("extensions"), dict) else {}
    for name in ("EXT_texture_webp",):  # Pillow decodes WebP
        if isinstance(extensions.get(name), dict) and "source" in extensions[name]:
            gltf.item("images", extensions[name]["source"], f"texture {texture_index}'s {name}")
            return extensions[name]["source"]
    if "source" not in texture:
        kinds = [n for n in extensions if n in ("KHR_texture_basisu", "EXT_texture_avif", "MSFT_texture_dds")]
        if kinds:
            raise gltf.fail(f"texture {texture_index}'s image is in {kinds[0]}'s format, which dermis does not read "
                            "(export the textures as PNG or JPEG)")
        raise gltf.fail(f"texture {texture_index} has no image (no 'source'); the file is corrupt")
    gltf.item("images", texture["source"], f"texture {texture_index}")
    return texture["source"]


def _decode(gltf: GltfFile, image_index, where: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    from ..images import check_image_header
    from ..native_output import quiet_native_output

    data, name = gltf.image_bytes(image_index, where)
    try:
        with quiet_native_output():
            image = Image.open(io.BytesIO(data))
            check_image_header(image.size, name)
            return np.asarray(image.convert("RGB"))
    except DermisError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        reason = " ".join(str(exc).split())[:100] or type(exc).__name__
        raise DermisError(f"{name}: the image cannot be decoded ({reason}); re-export it as PNG or JPEG") from None


def material_maps(gltf: GltfFile, material: dict | None, notices: list[str]) -> dict[str, MapImage]:
    """The material's maps by dermis kind (decoded here, once per image)."""
    if material is None:
        return {}
    label = f"material '{material['name']}'" if isinstance(material.get("name"), str) else "the material"
    pbr = material.get("pbrMetallicRoughness") if isinstance(material.get("pbrMetallicRoughness"), dict) else {}
    maps: dict[str, MapImage] = {}
    decoded: dict[int, np.ndarray] = {}
    for slot, kind, space, channel in SLOTS:
        info = (pbr if slot == "baseColorTexture" else material).get(slot)
        if not isinstance(info, dict):
            continue
        where = f"{label}'s {slot}"
        image = _image_index(gltf, info.get("index"), where)
        if image not in decoded:
            decoded[image] = _decode(gltf, image, where)
        data = decoded[image]
        data = data[:, :, channel: channel + 1] if channel is not None else data
        maps[kind] = MapImage(kind, np.ascontiguousarray(data), space, f"{gltf.path} ({slot})")
    factor = gltf.numbers(pbr, "baseColorFactor", 4, f"{label}'s baseColorFactor", [1.0, 1.0, 1.0, 1.0])[:3]
    if not np.allclose(factor, 1.0):
        # the factor alone is a colour map of one texel: the file's colour, as the spec means it (a colour
        # map given beside the file replaces it)
        maps["color"] = _tinted(maps.get("color"), np.clip(factor, 0.0, 1.0), gltf)
    for slot, why in NOT_READ.items():
        if isinstance((pbr if slot.startswith("metallic") else material).get(slot), dict):
            notices.append(f"{gltf.path}: {label}'s {slot} is not read ({why})")
    return maps


def _tinted(color: MapImage | None, factor: np.ndarray, gltf: GltfFile) -> MapImage:
    """The colour map times baseColorFactor (in linear light, as the spec multiplies), or the factor alone."""
    from ..images import linear_to_srgb, srgb_to_linear

    if color is None:
        texel = np.rint(linear_to_srgb(factor) * 255.0).astype(np.uint8).reshape(1, 1, 3)
        return MapImage("color", texel, "srgb", f"{gltf.path} (baseColorFactor)")
    linear = srgb_to_linear(color.data.astype(np.float32) / 255.0) * factor.astype(np.float32)
    data = np.rint(linear_to_srgb(linear) * 255.0).astype(np.uint8)
    return MapImage("color", data, "srgb", f"{color.source} x baseColorFactor")

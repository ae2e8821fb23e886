"""The benchmark's dev maps: every map image under SHARED/maps/ipa-dev, without the
ground-truth label images, sorted by name. Shared by the fleet benchmarks."""
from pathlib import Path


def dev_maps(shared: str) -> list[Path]:
    maps = sorted(Path(shared, "maps", "ipa-dev").glob("*.png"))
    maps = [m for m in maps if not m.name.endswith("_gt_segmentation.png")]
    if not maps:
        raise SystemExit(f"no maps under {shared}/maps/ipa-dev")
    return maps

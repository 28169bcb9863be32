"""Offline map making with numpy/scipy (no GL): environment cubes, and later AO, masks, blurs."""

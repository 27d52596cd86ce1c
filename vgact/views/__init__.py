"""The render-views algorithms: offscreen rendering, Set-of-Mark marks, view selection, sight lines."""

# The compiled module; the public API and its documentation are in __init__.pyi.
from typing import Any, Callable, Dict, List, Optional, Tuple

from . import Config

__version__: str

def config_keys() -> List[Tuple[str, str, str]]: ...
def run_native(
    config: Config, threads: Optional[int] = None, progress: Optional[Callable[[dict], Any]] = None
) -> Tuple[dict, List[dict], List[dict]]: ...
def sweep(file_or_name: str, out: Optional[str] = None, jobs: Optional[int] = None, **options: Any) -> Dict[str, Any]: ...
def analyze_curve(t: List[float], area: List[float], *, bootstrap: int = 200, seed: int = 1) -> dict: ...
def analyze_images_native(
    path: str,
    pixel_size: float,
    interval: float,
    *,
    threshold: Optional[int] = None,
    polarity: str = "auto",
    bootstrap: int = 200,
    seed: int = 1,
    out: Optional[str] = None,
    overlays: bool = False,
) -> Tuple[List[dict], Optional[dict], str, Tuple[int, int]]: ...

class Simulation:  # the base of microcolony.Simulation (documented in __init__.pyi)
    def __getattr__(self, name: str) -> Any: ...

"""Peak memory of one benchmark (issue 7): host resident set and device allocator peaks.

Host: Linux keeps the resident-set high-water mark (VmHWM in /proc/self/status); writing "5"
to /proc/self/clear_refs resets it to the current resident set, so the peak of each
benchmark is measured on its own, within one process. Where that is unavailable the
process-lifetime peak (getrusage) is reported and labelled so. Device: the allocator's
peak_bytes_in_use where the backend reports it (GPUs; XLA CPU reports none: null)."""

import resource

import jax


def reset_host_peak() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def host_peak_mib() -> float:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def device_peak_mib():
    """Largest allocator peak over the local devices, MiB, or None where not reported."""
    peaks = []
    for d in jax.local_devices():
        try:
            stats = d.memory_stats()
        except Exception:  # noqa: BLE001 - backends without allocator statistics
            stats = None
        if stats and "peak_bytes_in_use" in stats:
            peaks.append(stats["peak_bytes_in_use"] / 2**20)
    return max(peaks) if peaks else None


class Peak:
    """with Peak() as p: ...; then p.report() -> dict of the block's peaks."""

    def __enter__(self):
        self.scoped = reset_host_peak()
        return self

    def __exit__(self, *exc):
        self.host = host_peak_mib()
        self.device = device_peak_mib()
        return False

    def report(self) -> dict:
        return {
            "host_peak_mib": self.host,
            "host_peak_scope": "this benchmark" if self.scoped else "process lifetime",
            "device_peak_mib": self.device,
        }

"""The error of a scene that fails its checks (every problem at once)."""


class SceneError(ValueError):
    """Every problem of one scene, found in one pass (`problems`, one message each).

    A ValueError, so callers that catch ValueError keep working; with one problem its message
    is that problem's message (after the source, where one is named).

    **Fields:**

    - `problems`: the messages, a tuple of str (built from the iterable given first).
    - `source`: where the scene came from (e.g. `"scene 'name'"`), or None (the default).
    """

    def __init__(self, problems, source=None):
        self.problems = tuple(problems)
        self.source = source
        if len(self.problems) == 1:
            msg = f"{source}: {self.problems[0]}" if source else self.problems[0]
        else:
            where = f" in {source}" if source else ""
            msg = f"{len(self.problems)} problems{where}:\n" + "\n".join(
                f"  - {p}" for p in self.problems
            )
        super().__init__(msg)

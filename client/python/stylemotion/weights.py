"""Style weights: {style: weight}, as the CLI and the server read them."""


def parse_weights(text):
    """'march=0.5,quickwalk=0.5' -> {'march': 0.5, 'quickwalk': 0.5}."""
    weights = {}
    for item in text.split(","):
        style, sep, weight = item.partition("=")
        if not sep or not style.strip():
            raise ValueError(f"'{item}' is not STYLE=WEIGHT")
        weights[style.strip()] = float(weight)
    return weights


def normalised(weights):
    total = sum(weights.values())
    return {s: w / total for s, w in weights.items() if w > 0}


def weights_match(frame, weights, tolerance=1e-3):
    """Whether the frame's weights in effect are `weights` (normalised)."""
    in_effect = {w.style: w.weight for w in frame.style}
    wanted = normalised(weights)
    return (set(in_effect) == set(wanted) and
            all(abs(in_effect[s] - wanted[s]) <= tolerance for s in wanted))

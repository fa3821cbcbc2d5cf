"""a4 · carried reads grip but is not declared active: no regime input, so it cannot be made passive."""

EXPECTED_SCORE = 6

# %% solution
def build_network(horizon=2):
    net = Network()
    net.action("v", (), nominal=lambda known: 0.1 * jnp.sign(known["target"] - known["obj"]))
    net.action("close", ())
    net.sensed("target", ())
    net.component("grip", lambda grip, close: grip + CLOSE_RATE * close * (1.0 - grip),
                  inputs=(prev("grip"), "close"), shape=())
    net.component("hand", lambda hand, v: hand + DT * v, inputs=(prev("hand"), "v"), shape=())
    net.connection("carried", lambda grip, hand, obj: grip * near(hand, obj),
                   inputs=("grip", prev("hand"), prev("obj")), shape=())
    net.component("obj", lambda obj, hand, carried: obj + carried * (hand - obj),
                  inputs=(prev("obj"), "hand", "carried"), shape=())
    net.goal("g", lambda obj, target: (obj - target) ** 2, inputs=("obj", "target"))
    return net.build(horizon=horizon)

//! Host bindings generated from `wit/` (the `host-view` world: every kind's exports and every
//! host import, so one set of types serves all kinds).

wasmtime::component::bindgen!({
    path: "../../wit",
    world: "enact:plugin/host-view",
    // The combined model and the simulator can fail (a node the host no longer holds): such
    // calls trap the plugin with the host's message.
    imports: {
        "enact:plugin/combined-model": trappable,
        "enact:plugin/simulator": trappable,
    },
});

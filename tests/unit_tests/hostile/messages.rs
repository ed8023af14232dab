//! Item 12: messages a user reads — one problem once, in the scene's words, with the key.

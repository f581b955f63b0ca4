// Every object library of a room gets this translation unit so that a room without sources yet
// still forms a valid CMake target. It defines nothing.

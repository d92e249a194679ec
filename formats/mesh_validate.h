// Checks a mesh file before any parser sees it: only the formats bingrasp tests reach assimp,
// and a declared element count the file's size cannot hold is refused at once (assimp would
// loop or allocate gigabytes first). Kept apart from LoadMesh so either can change alone.
#pragma once

#include <string>
#include <vector>

namespace Assimp {
class Importer;
}

namespace bingrasp {

// Lower-case extensions LoadMesh accepts, with the dot: ".obj", ".stl", ...
const std::vector<std::string>& SupportedMeshExtensions();

// Throws InputError naming `path` when it is missing, a directory or other non-regular file,
// unreadable, empty, of an unsupported format (by extension, or by content: a ZIP archive,
// a file whose first bytes are not of its extension's format), or declares more elements
// than it can hold (PLY, binary STL, OFF), or has an OFF face index out of range. Appends
// warnings that do not stop loading (an OBJ's missing material library) to `warnings`.
void CheckMeshFile(const std::string& path, std::vector<std::string>* warnings);

// Removes every importer but those of SupportedMeshExtensions() from `importer`, so that
// assimp's content-based fallback cannot hand a file to an untested reader.
void RestrictToSupportedImporters(Assimp::Importer* importer);

}  // namespace bingrasp

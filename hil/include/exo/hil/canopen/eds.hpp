#pragma once
/// @file
/// CiA 306 electronic data sheet (EDS / DCF) loader: builds an ObjectDictionary from an INI file
/// read by IniFile (ini_file.hpp); this layer applies the CiA 306 rules to its sections and keys.
///
/// What is read:
/// - [MandatoryObjects], [OptionalObjects], [ManufacturerObjects]: SupportedObjects=N and keys
///   1..N naming the object indices. These lists are authoritative: every listed object must have
///   its section, every object section ([1000], [6041], ...) must be listed, and an index may be
///   listed once.
/// - Object sections [IIII] (hex index) with ParameterName (mandatory), ObjectType (0x7 VAR,
///   0x8 ARRAY, 0x9 RECORD; 0x2 DOMAIN is read as a VAR; missing means VAR), and for a VAR:
///   DataType and AccessType (mandatory), DefaultValue, LowLimit, HighLimit, PDOMapping (0/1,
///   missing means 0), ParameterValue (a DCF's configured value, which then becomes the power-on
///   value). For ARRAY/RECORD: SubNumber (mandatory; must equal the number of [IIIIsubS]
///   sections present) and the sub-sections [IIIIsubS] (sub-index S in hex) with the VAR keys.
///   CompactSubObj=N (CiA 306 compact storage of arrays) is expanded: sub 0 UNSIGNED8 ro = N and
///   subs 1..N with the object's DataType/AccessType/PDOMapping/DefaultValue, names
///   "<ParameterName><S>" unless [IIIIName] gives them, values from [IIIIValue] when present.
/// - [DeviceInfo]: kept as key/value text in EdsDevice::device_info (not interpreted).
/// - Keys are matched case-insensitively (CiA 306); a key given twice in one section is an error
///   (whatever its spelling), as is the same index spelled twice ([1a00] and [1A00]).
///
/// Numbers: decimal ("-12"), hex with 0x prefix ("0x1A"), octal with a leading 0 ("017"), and
/// "$NODEID" (case-insensitive) added to or standing alone ("$NODEID+0x180", "0x180+$NODEID").
/// For signed types a hex literal may give the two's complement bit pattern ("0xFFFF" = -1 for
/// INTEGER16). An empty DefaultValue means 0 (empty for strings). REAL32/REAL64 are decimal
/// floating point, or 0x.. for the raw IEEE bit pattern. VISIBLE_STRING defaults are the text as
/// is; OCTET_STRING and DOMAIN defaults are hex byte pairs ("01 02 A0" or "0102A0"). The capacity
/// of a variable-size entry is the length of its default value.
///
/// Every error throws EdsError whose what() reads
/// `<file>:<line>: [<section>] <key>: <what was found>; expected <what>` where <line> is the line
/// of the key (or of the section header when the key is missing); parts that do not apply are
/// left out. That holds for the INI syntax errors too (a line without '=', an unmatched '[', a key
/// before any section, a duplicate key or section in any spelling), which IniFile (ini_file.hpp)
/// reports while reading the file, once, before the CiA 306 rules here are applied.

#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

#include "exo/hil/canopen/cob_id.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"

namespace exo::hil::canopen {

/// A malformed EDS file. what() is the full message (see the file comment); the parts are kept
/// for callers and tests.
class EdsError : public std::runtime_error {
 public:
  EdsError(std::filesystem::path file, std::string section, std::string key, int line,
           const std::string& message);
  [[nodiscard]] const std::filesystem::path& File() const noexcept { return file_; }
  /// Section name without brackets, e.g. "6041" or "1018sub1"; empty when none applies.
  [[nodiscard]] const std::string& Section() const noexcept { return section_; }
  /// Key name as spelled in the file, e.g. "DataType"; empty when none applies.
  [[nodiscard]] const std::string& Key() const noexcept { return key_; }
  /// Line number (1-based) the error refers to; 0 when unknown.
  [[nodiscard]] int Line() const noexcept { return line_; }

 private:
  std::filesystem::path file_;
  std::string section_;
  std::string key_;
  int line_;
};

/// An EDS as loaded: the dictionary with $NODEID resolved, plus [DeviceInfo] as text.
struct EdsDevice {
  ObjectDictionary od;
  std::map<std::string, std::string> device_info;  ///< [DeviceInfo] key -> value, as written
};

/// Loads an EDS/DCF for node `node_id` (1..127; $NODEID is replaced by it).
/// Throws EdsError as described in the file comment, and std::invalid_argument for a bad
/// node_id.
EdsDevice LoadEdsDevice(const std::filesystem::path& path, std::uint8_t node_id);

/// LoadEdsDevice(path, node_id).od.
ObjectDictionary LoadEds(const std::filesystem::path& path, std::uint8_t node_id);

}  // namespace exo::hil::canopen

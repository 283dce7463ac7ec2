// isph_case_format_doc: rewrite the key tables of docs/case-format.md from the case schema
// (src/isph/io/case_schema.cpp). Each table sits between "<!-- schema-table: NAME -->" and
// "<!-- end schema-table -->"; the prose around them is left as it is.
//
//   isph_case_format_doc docs/case-format.md           rewrite the file
//   isph_case_format_doc --check docs/case-format.md   exit 1 if the file is out of date
#include "isph/io/case_schema.hpp"

#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

int main(int argc, char** argv)
{
    const bool check = argc == 3 && std::string(argv[1]) == "--check";
    if (argc != 2 && !check)
    {
        std::fprintf(stderr, "usage: %s [--check] docs/case-format.md\n", argv[0]);
        return 2;
    }
    const std::string path = argv[argc - 1];
    std::ifstream in(path, std::ios::binary);
    if (!in)
    {
        std::fprintf(stderr, "%s: cannot read %s\n", argv[0], path.c_str());
        return 2;
    }
    std::ostringstream text;
    text << in.rdbuf();
    try
    {
        const std::string updated = isph::io::schema::with_generated_tables(text.str());
        if (updated == text.str())
            return 0;
        if (check)
        {
            std::fprintf(stderr, "%s: the key tables are out of date\n", path.c_str());
            return 1;
        }
        std::ofstream out(path, std::ios::binary);
        out << updated;
        if (!out)
        {
            std::fprintf(stderr, "%s: cannot write %s\n", argv[0], path.c_str());
            return 2;
        }
        std::printf("%s: key tables rewritten\n", path.c_str());
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "%s: %s: %s\n", argv[0], path.c_str(), e.what());
        return 2;
    }
    return 0;
}
